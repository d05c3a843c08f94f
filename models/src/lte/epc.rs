//! The EPC's user plane as ns-3's `PointToPointEpcHelper` builds it: PGW, SGW and MME nodes,
//! the S5 link (SGW–PGW, 14.0.0.0/30) and S11 link (MME–SGW, 13.0.0.0/30), one S1-U link per
//! eNB (10.0.0.0/30 onwards, MTU 2000), X2 links between eNBs (12.0.0.0/30 onwards, MTU 3000),
//! all 10 Gb/s without delay; the PGW's TUN device
//! (`ns3::VirtualNetDevice`, 7.0.0.1/8, MTU 30000) and the UEs' addresses from 7.0.0.2 on.
//!
//! User packets travel in GTP-U over UDP port 2152: the PGW classifies a downlink packet by its
//! UE's TFTs and tunnels it to the SGW, the SGW relays it to the UE's eNB, the eNB hands it to
//! the bearer; the uplink the other way, the PGW putting the user's packet back on its TUN for
//! the IPv4 stack to route. One TEID names a bearer on every leg, as in ns-3.
//!
//! This is the data plane; bearers are set up with [`EpcHelper::add_bearer`]. The control plane
//! (MME, S11, S1-AP, the NAS attach) comes next and will set them up the same way.

use super::pdcp::LtePdcp;
use super::tft::{Direction, Tft, TftClassifier};
use crate::internet::{assign_addresses, install_internet_stack, Datagram, UdpSocket};
use crate::link::virtual_device::{self, VirtualNetDevice};
use crate::link::{add_device, install_point_to_point, NetDevice};
use crate::network::headers::{GtpuHeader, Ipv4Header, GTPU_PORT};
use crate::network::{InetSocketAddress, Ipv4Address, Ipv4Mask, Packet};
use crate::node::Node;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, Object, ObjectId, ObjectType, Simulation, TracedCallback};
use std::collections::BTreeMap;
use std::fmt;

/// Why the EPC could not be built or a bearer set up.
#[derive(Debug)]
pub enum EpcError {
    /// A node, device, link or socket could not be made.
    Build(String),
    /// The eNB application is not one this helper made.
    UnknownEnb(ObjectId),
    /// Every address of 7.0.0.0/8 is given.
    AddressesExhausted,
}

impl fmt::Display for EpcError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EpcError::Build(e) => write!(f, "the EPC could not be built: {e}"),
            EpcError::UnknownEnb(a) => write!(f, "{a:?} is not an eNB application of this EPC"),
            EpcError::AddressesExhausted => {
                write!(f, "the UE address pool 7.0.0.0/8 is exhausted (7.0.0.2 to 7.255.255.254 are given)")
            }
        }
    }
}

impl std::error::Error for EpcError {}

fn build<E: fmt::Display>(e: E) -> EpcError {
    EpcError::Build(e.to_string())
}

/// The PGW: the TUN device's packets out through S5, S5's packets back onto the TUN.
#[derive(Debug, Default)]
pub struct EpcPgwApplication {
    tun: Option<ObjectId>,
    socket: Option<ObjectId>,
    sgw: Ipv4Address,
    /// Each UE's bearers (TFTs) and their TEIDs.
    ues: BTreeMap<Ipv4Address, (TftClassifier, BTreeMap<u8, u32>)>,
    rx_from_tun: TracedCallback<Packet>,
    rx_from_s5: TracedCallback<Packet>,
}

/// The SGW: relays tunnels between the eNBs' S1-U and the PGW's S5.
#[derive(Debug, Default)]
pub struct EpcSgwApplication {
    socket: Option<ObjectId>,
    pgw: Ipv4Address,
    /// Each bearer's eNB (its S1-U address).
    enbs: BTreeMap<u32, Ipv4Address>,
}

/// A bearer at an eNB.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct EnbBearer {
    rnti: u16,
    bearer: u8,
    pdcp: Option<ObjectId>,
}

/// An eNB's S1-U end: tunnels from the SGW to its bearers and back.
#[derive(Debug, Default)]
pub struct EpcEnbApplication {
    socket: Option<ObjectId>,
    sgw: Ipv4Address,
    /// Each TEID's UE (RNTI) and bearer, and the bearer's PDCP at the eNB once it has one.
    bearers: BTreeMap<u32, EnbBearer>,
    rx_from_s1u: TracedCallback<(u16, u8, Packet)>,
    rx_from_radio: TracedCallback<Packet>,
}

macro_rules! epc_object {
    ($t:ident, $name:literal, $help:literal, $($trace:literal, $traced:literal, $field:ident),*) => {
        impl Object for $t {}
        impl ObjectType for $t {
            const NAME: &'static str = $name;
            fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
                t.help($help).group("Lte")$(.trace($trace, $traced, |a| &mut a.$field))*
            }
        }
        register_type!($t);
    };
}
epc_object!(
    EpcPgwApplication,
    "ns3::EpcPgwApplication",
    "The PGW's user plane: TUN to S5 and back.",
    "RxFromTun",
    "A packet from the TUN device (to a UE).",
    rx_from_tun,
    "RxFromS1u",
    "A packet out of an S5 tunnel (from a UE; ns-3's name).",
    rx_from_s5
);
epc_object!(EpcSgwApplication, "ns3::EpcSgwApplication", "The SGW's user plane: S1-U to S5 and back.",);
epc_object!(
    EpcEnbApplication,
    "ns3::EpcEnbApplication",
    "An eNB's S1-U end.",
    "RxFromS1u",
    "A packet out of an S1-U tunnel for a bearer (RNTI, bearer, packet).",
    rx_from_s1u,
    "RxFromEnb",
    "A packet from a bearer, into its S1-U tunnel.",
    rx_from_radio
);

/// The PGW's TUN device took a packet for a UE: classify it and tunnel it to the SGW.
fn pgw_from_tun(sim: &mut Simulation, app: ObjectId, packet: Packet, _protocol: u16) -> bool {
    let now = sim.now();
    let Ok(ue) = packet.peek_header::<Ipv4Header>().map(|ip| ip.destination) else { return false };
    let Ok(a) = sim.get_mut::<EpcPgwApplication>(app) else { return false };
    a.rx_from_tun.fire(now, &packet);
    let Some((tft, teids)) = a.ues.get_mut(&ue) else { return false };
    let Some(teid) = tft.classify(&packet, Direction::Downlink).and_then(|b| teids.get(&b).copied()) else {
        return false;
    };
    let (socket, sgw) = (a.socket, a.sgw);
    socket.is_some_and(|s| tunnel(sim, s, packet, teid, sgw))
}

/// `packet` in GTP-U with `teid`, to `to`'s port 2152 from `socket`.
fn tunnel(sim: &mut Simulation, socket: ObjectId, mut packet: Packet, teid: u32, to: Ipv4Address) -> bool {
    packet.push_header(&GtpuHeader::g_pdu(teid, packet.len()));
    UdpSocket::send_to(sim, socket, packet, InetSocketAddress::new(to, GTPU_PORT)).is_ok()
}

/// A datagram's GTP-U header and the user packet inside.
fn untunnel(d: Datagram) -> Option<(u32, Packet)> {
    let mut p = d.packet;
    let h = p.pop_header::<GtpuHeader>().ok()?;
    (h.message_type == GtpuHeader::G_PDU).then_some((h.teid, p))
}

fn pgw_from_s5(sim: &mut Simulation, app: ObjectId, d: Datagram) {
    let now = sim.now();
    let Some((_, packet)) = untunnel(d) else { return };
    let Ok(a) = sim.get_mut::<EpcPgwApplication>(app) else { return };
    a.rx_from_s5.fire(now, &packet);
    if let Some(tun) = a.tun {
        virtual_device::receive(sim, tun, packet, crate::network::headers::ether_type::IPV4);
    }
}

fn sgw_received(sim: &mut Simulation, app: ObjectId, d: Datagram) {
    let Ok(a) = sim.get::<EpcSgwApplication>(app) else { return };
    let from_pgw = d.from.ip == a.pgw;
    let Some((teid, packet)) = untunnel(d) else { return };
    let Ok(a) = sim.get::<EpcSgwApplication>(app) else { return };
    let to = if from_pgw {
        let Some(&enb) = a.enbs.get(&teid) else { return };
        enb
    } else {
        a.pgw
    };
    if let Some(s) = a.socket {
        tunnel(sim, s, packet, teid, to);
    }
}

fn enb_from_s1u(sim: &mut Simulation, app: ObjectId, d: Datagram) {
    let now = sim.now();
    let Some((teid, packet)) = untunnel(d) else { return };
    let Ok(a) = sim.get::<EpcEnbApplication>(app) else { return };
    let Some(b) = a.bearers.get(&teid).copied() else { return };
    // A radio bearer's RNTI is the one its connection got.
    let rnti = b.pdcp.and_then(|p| sim.get::<LtePdcp>(p).ok()).map_or(b.rnti, |p| p.rnti);
    if let Ok(a) = sim.get_mut::<EpcEnbApplication>(app) {
        a.rx_from_s1u.fire(now, &(rnti, b.bearer, packet.clone()));
    }
    if let Some(pdcp) = b.pdcp {
        super::pdcp::transmit(sim, pdcp, packet);
    }
}

/// An uplink SDU out of a bearer's PDCP at the eNB (its upper sink): into the bearer's S1-U
/// tunnel.
fn enb_from_pdcp(sim: &mut Simulation, pdcp: ObjectId, packet: Packet) {
    let now = sim.now();
    let Some(&(app, teid)) = sim.extension_mut::<EpcRadioBearers>().0.get(&pdcp) else { return };
    let Ok(a) = sim.get_mut::<EpcEnbApplication>(app) else { return };
    a.rx_from_radio.fire(now, &packet);
    let (socket, sgw) = (a.socket, a.sgw);
    if let Some(s) = socket {
        tunnel(sim, s, packet, teid, sgw);
    }
}

/// Each eNB-side PDCP of a bearer carried over the EPC: its eNB application and TEID.
#[derive(Debug, Default)]
struct EpcRadioBearers(BTreeMap<ObjectId, (ObjectId, u32)>);

impl EpcEnbApplication {
    /// The `RxFromS1u` trace (RNTI, bearer, the user's packet).
    pub fn rx_from_s1u_trace(&mut self) -> &mut TracedCallback<(u16, u8, Packet)> {
        &mut self.rx_from_s1u
    }
}

/// A bearer's uplink packet (from its PDCP) into its S1-U tunnel; false if the bearer has no
/// tunnel here.
pub fn enb_send_uplink(sim: &mut Simulation, app: ObjectId, rnti: u16, bearer: u8, packet: Packet) -> bool {
    let now = sim.now();
    let Ok(a) = sim.get_mut::<EpcEnbApplication>(app) else { return false };
    a.rx_from_radio.fire(now, &packet);
    let found = a.bearers.iter().find(|(_, b)| (b.rnti, b.bearer) == (rnti, bearer));
    let Some(teid) = found.map(|(&t, _)| t) else { return false };
    let (socket, sgw) = (a.socket, a.sgw);
    socket.is_some_and(|s| tunnel(sim, s, packet, teid, sgw))
}

/// A UDP socket of `node` bound to `address`:2152 handing its datagrams to `f(app)`.
fn gtpu_socket(
    sim: &mut Simulation,
    node: ObjectId,
    address: Ipv4Address,
    app: ObjectId,
    f: fn(&mut Simulation, ObjectId, Datagram),
) -> Result<ObjectId, EpcError> {
    let s = UdpSocket::create(sim, node).map_err(build)?;
    UdpSocket::bind(sim, s, InetSocketAddress::new(address, GTPU_PORT)).map_err(build)?;
    UdpSocket::set_recv_callback(sim, s, app, f).map_err(build)?;
    Ok(s)
}

/// The EPC of one LTE network (ns-3 `PointToPointEpcHelper`).
#[derive(Debug)]
pub struct EpcHelper {
    /// The PGW node.
    pub pgw: ObjectId,
    /// The SGW node.
    pub sgw: ObjectId,
    /// The MME node.
    pub mme: ObjectId,
    /// The PGW's TUN device (7.0.0.1).
    pub tun: ObjectId,
    next_ue: u32,
    x2_links: u32,
}

/// What the EPC of a simulation keeps at run time (an extension of the `Simulation`, so the
/// RRC reaches it when a UE connects): its gateways' applications, each eNB's, and the next
/// TEID.
#[derive(Debug, Default)]
pub(crate) struct EpcState {
    pgw_app: Option<ObjectId>,
    sgw_app: Option<ObjectId>,
    enbs: Vec<ObjectId>,
    /// Each cell's eNB application.
    pub(crate) cells: BTreeMap<u16, ObjectId>,
    next_teid: u32,
}

/// A point-to-point link of the EPC: 10 Gb/s, no delay, `mtu`.
fn epc_link(
    sim: &mut Simulation,
    a: ObjectId,
    b: ObjectId,
    mtu: u16,
) -> Result<(ObjectId, ObjectId), EpcError> {
    let devices = [("DataRate", "10Gb/s".into()), ("Mtu", u64::from(mtu).into())];
    let (da, db, _) =
        install_point_to_point(sim, a, b, &devices, &[("Delay", "0s".into())]).map_err(build)?;
    Ok((da, db))
}

impl EpcHelper {
    /// The PGW, SGW and MME with their links, the TUN device and the S5 user plane.
    pub fn new(sim: &mut Simulation) -> Result<EpcHelper, EpcError> {
        let node = |sim: &mut Simulation| -> Result<ObjectId, EpcError> {
            let n = Node::create(sim).map_err(build)?.id();
            install_internet_stack(sim, n).map_err(build)?;
            Ok(n)
        };
        let (pgw, sgw, mme) = (node(sim)?, node(sim)?, node(sim)?);
        let tun = sim.create_with::<VirtualNetDevice>(&[("Mtu", 30000u64.into())]).map_err(build)?.id();
        add_device(sim, pgw, tun).map_err(build)?;
        let slash = |p: u8| Ipv4Mask::from_prefix(p).expect("a prefix");
        assign_addresses(sim, &[tun], Ipv4Address::new(7, 0, 0, 0), slash(8)).map_err(build)?;
        let (s5_sgw, s5_pgw) = epc_link(sim, sgw, pgw, 3000)?;
        let s5 = assign_addresses(sim, &[s5_sgw, s5_pgw], Ipv4Address::new(14, 0, 0, 0), slash(30))
            .map_err(build)?;
        let (s11_mme, s11_sgw) = epc_link(sim, mme, sgw, 3000)?;
        assign_addresses(sim, &[s11_mme, s11_sgw], Ipv4Address::new(13, 0, 0, 0), slash(30))
            .map_err(build)?;
        let pgw_app = sim.create::<EpcPgwApplication>().map_err(build)?.id();
        let sgw_app = sim.create::<EpcSgwApplication>().map_err(build)?.id();
        let pgw_socket = gtpu_socket(sim, pgw, s5[1], pgw_app, pgw_from_s5)?;
        // One socket for both sides: what comes from the PGW goes to an eNB, the rest to the PGW.
        let sgw_socket = gtpu_socket(sim, sgw, Ipv4Address::ANY, sgw_app, sgw_received)?;
        virtual_device::set_send_handler(sim, tun, pgw_app, pgw_from_tun).map_err(build)?;
        let p = sim.get_mut::<EpcPgwApplication>(pgw_app).map_err(build)?;
        (p.tun, p.socket, p.sgw) = (Some(tun), Some(pgw_socket), s5[0]);
        let s = sim.get_mut::<EpcSgwApplication>(sgw_app).map_err(build)?;
        (s.socket, s.pgw) = (Some(sgw_socket), s5[1]);
        *sim.extension_mut::<EpcState>() =
            EpcState { pgw_app: Some(pgw_app), sgw_app: Some(sgw_app), next_teid: 1, ..EpcState::default() };
        Ok(EpcHelper { pgw, sgw, mme, tun, next_ue: 2, x2_links: 0 })
    }

    /// An eNB joins: its S1-U link to the SGW (10.0.0.0/30 for the first, then the next /30)
    /// and its S1-U application; returns the application.
    pub fn add_enb(&mut self, sim: &mut Simulation, enb: ObjectId) -> Result<ObjectId, EpcError> {
        if crate::internet::ipv4_of(sim, enb).is_err() {
            install_internet_stack(sim, enb).map_err(build)?;
        }
        let (on_enb, on_sgw) = epc_link(sim, enb, self.sgw, 2000)?;
        let subnet = Ipv4Address::new(10, 0, 0, 0).0 + 4 * sim.extension_mut::<EpcState>().enbs.len() as u32;
        let mask = Ipv4Mask::from_prefix(30).expect("a prefix");
        let s1u = assign_addresses(sim, &[on_enb, on_sgw], Ipv4Address(subnet), mask).map_err(build)?;
        let app = sim.create::<EpcEnbApplication>().map_err(build)?.id();
        let socket = gtpu_socket(sim, enb, s1u[0], app, enb_from_s1u)?;
        let a = sim.get_mut::<EpcEnbApplication>(app).map_err(build)?;
        (a.socket, a.sgw) = (Some(socket), s1u[1]);
        sim.extension_mut::<EpcState>().enbs.push(app);
        Ok(app)
    }

    /// An X2 link between two eNB nodes (ns-3 `AddX2Interface`: point-to-point, 10 Gb/s, no
    /// delay, MTU 3000, the next 12.0.0.0/30 subnet); returns their X2 addresses. The X2
    /// application (handover signalling) comes with handover.
    pub fn add_x2_interface(
        &mut self,
        sim: &mut Simulation,
        enb1: ObjectId,
        enb2: ObjectId,
    ) -> Result<(Ipv4Address, Ipv4Address), EpcError> {
        let (d1, d2) = epc_link(sim, enb1, enb2, 3000)?;
        let subnet = Ipv4Address::new(12, 0, 0, 0).0 + 4 * self.x2_links;
        self.x2_links += 1;
        let mask = Ipv4Mask::from_prefix(30).expect("a prefix");
        let a = assign_addresses(sim, &[d1, d2], Ipv4Address(subnet), mask).map_err(build)?;
        Ok((a[0], a[1]))
    }

    /// The next UE address (7.0.0.2 onwards, in the order asked, as ns-3 gives them); an error
    /// once the /8 is used up.
    pub fn assign_ue_address(&mut self) -> Result<Ipv4Address, EpcError> {
        // Host numbers 2 to 2^24 - 2 (1 is the PGW's, the last the broadcast).
        if self.next_ue >= (1 << 24) - 1 {
            return Err(EpcError::AddressesExhausted);
        }
        self.next_ue += 1;
        Ok(Ipv4Address(Ipv4Address::new(7, 0, 0, 0).0 + self.next_ue - 1))
    }

    /// Gives UE device `device` the next UE address on an interface of its node's IPv4 stack
    /// (installed if missing) and a default route through the PGW (7.0.0.1), as IoD-Sim sets
    /// its UEs up; returns the address.
    pub fn assign_ue_ipv4(
        &mut self,
        sim: &mut Simulation,
        device: ObjectId,
    ) -> Result<Ipv4Address, EpcError> {
        use crate::internet::{add_address, add_interface, ipv4_of, set_default_route};
        let node = sim.get::<super::device::LteUeNetDevice>(device).map_err(build)?.core().node;
        let node = node.ok_or_else(|| EpcError::Build("the UE device is on no node".into()))?;
        if ipv4_of(sim, node).is_err() {
            install_internet_stack(sim, node).map_err(build)?;
        }
        let address = self.assign_ue_address()?;
        let ip = ipv4_of(sim, node).map_err(build)?;
        let interface = add_interface(sim, ip, device).map_err(build)?;
        add_address(sim, ip, interface, address, Ipv4Mask::from_prefix(8).expect("a prefix"))
            .map_err(build)?;
        set_default_route(sim, node, Ipv4Address::new(7, 0, 0, 1)).map_err(build)?;
        Ok(address)
    }

    /// Sets up the tunnels of bearer `bearer` of the UE at `ue` (RNTI `rnti` at the eNB of
    /// application `enb_app`) with `tft`; returns its TEID.
    pub fn add_bearer(
        &mut self,
        sim: &mut Simulation,
        ue: Ipv4Address,
        enb_app: ObjectId,
        rnti: u16,
        bearer: u8,
        tft: Tft,
    ) -> Result<u32, EpcError> {
        tunnels(sim, ue, enb_app, EnbBearer { rnti, bearer, pdcp: None }, tft)
    }

    /// Carries data radio bearer `radio` of the UE device `ue_device` (its IPv4 address `ue`)
    /// over the EPC through the eNB of `enb_app`, with `tft` both ways (see [`activate_bearer`]);
    /// returns the TEID.
    pub fn activate_bearer(
        &mut self,
        sim: &mut Simulation,
        ue_device: ObjectId,
        ue: Ipv4Address,
        enb_app: ObjectId,
        radio: &super::helper::RadioBearer,
        tft: Tft,
    ) -> Result<u32, EpcError> {
        activate_bearer(sim, ue_device, ue, enb_app, radio, tft)
    }
}

/// Forgets the S1-U ends of the bearers whose eNB-side PDCPs are `pdcps` (their UE's context
/// is released): downlink packets for them are dropped at the eNB from now on.
pub(crate) fn release_bearers(sim: &mut Simulation, pdcps: &[ObjectId]) {
    let mut released = Vec::new();
    for pdcp in pdcps {
        if let Some(found) = sim.extension_mut::<EpcRadioBearers>().0.remove(pdcp) {
            released.push(found);
        }
    }
    for (app, teid) in released {
        if let Ok(a) = sim.get_mut::<EpcEnbApplication>(app) {
            a.bearers.remove(&teid);
        }
    }
}

/// The S1-U application of the eNB of cell `cell`, once it joined an EPC.
pub fn enb_application(sim: &Simulation, cell: u16) -> Option<ObjectId> {
    sim.extension::<EpcState>()?.cells.get(&cell).copied()
}

/// The IPv4 address of UE device `device` (its interface's first), if it has one.
pub(crate) fn ue_address(sim: &Simulation, device: ObjectId) -> Option<Ipv4Address> {
    let node = sim.get::<super::device::LteUeNetDevice>(device).ok()?.core().node?;
    let ip = crate::internet::ipv4_of(sim, node).ok()?;
    let p = sim.get::<crate::internet::Ipv4L3Protocol>(ip).ok()?;
    let interface = p.interfaces().iter().find(|i| i.device == device)?;
    interface.addresses.first().map(|a| a.local)
}

/// Carries data radio bearer `radio` of the UE device `ue_device` (its IPv4 address `ue`) over
/// the EPC through the eNB of `enb_app`, with `tft` both ways (ns-3's EPS bearer on a DRB; its
/// identity the DRB's): the UE device sends what its TFTs give this bearer into the bearer's
/// PDCP and takes what comes out up its IPv4 stack; the eNB's PDCP feeds and is fed by the
/// S1-U tunnel. Returns the TEID.
pub fn activate_bearer(
    sim: &mut Simulation,
    ue_device: ObjectId,
    ue: Ipv4Address,
    enb_app: ObjectId,
    radio: &super::helper::RadioBearer,
    tft: Tft,
) -> Result<u32, EpcError> {
    let bearer = radio.lcid.saturating_sub(2);
    let at_enb = EnbBearer { rnti: 0, bearer, pdcp: Some(radio.enb_pdcp) };
    let teid = tunnels(sim, ue, enb_app, at_enb, tft.clone())?;
    sim.extension_mut::<EpcRadioBearers>().0.insert(radio.enb_pdcp, (enb_app, teid));
    sim.get_mut::<LtePdcp>(radio.enb_pdcp).map_err(build)?.upper = Some((enb_from_pdcp, radio.enb_pdcp));
    sim.get_mut::<LtePdcp>(radio.ue_pdcp).map_err(build)?.upper = Some((super::device::ue_ip_up, ue_device));
    let d = sim.get_mut::<super::device::LteUeNetDevice>(ue_device).map_err(build)?;
    d.tfts.add(bearer, tft);
    d.bearer_pdcps.insert(bearer, radio.ue_pdcp);
    Ok(teid)
}

/// A new TEID for `at_enb`'s bearer: the eNB, the SGW and the PGW learn it.
fn tunnels(
    sim: &mut Simulation,
    ue: Ipv4Address,
    enb_app: ObjectId,
    at_enb: EnbBearer,
    tft: Tft,
) -> Result<u32, EpcError> {
    let state = sim.extension_mut::<EpcState>();
    if !state.enbs.contains(&enb_app) {
        return Err(EpcError::UnknownEnb(enb_app));
    }
    let (teid, sgw_app, pgw_app) = (state.next_teid, state.sgw_app, state.pgw_app);
    state.next_teid += 1;
    let (Some(sgw_app), Some(pgw_app)) = (sgw_app, pgw_app) else {
        return Err(EpcError::UnknownEnb(enb_app));
    };
    let enb = sim.get::<EpcEnbApplication>(enb_app).map_err(build)?;
    let enb_address =
        enb.socket.and_then(|s| sim.get::<UdpSocket>(s).ok()).and_then(|s| s.local()).map(|l| l.ip);
    let enb_address = enb_address.ok_or(EpcError::UnknownEnb(enb_app))?;
    sim.get_mut::<EpcEnbApplication>(enb_app).map_err(build)?.bearers.insert(teid, at_enb);
    sim.get_mut::<EpcSgwApplication>(sgw_app).map_err(build)?.enbs.insert(teid, enb_address);
    let p = sim.get_mut::<EpcPgwApplication>(pgw_app).map_err(build)?;
    let (tfts, teids) = p.ues.entry(ue).or_default();
    tfts.add(at_enb.bearer, tft);
    teids.insert(at_enb.bearer, teid);
    Ok(teid)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ue_addresses_run_from_7_0_0_2_to_the_end_of_the_pool() {
        let mut sim = Simulation::with_seed(1, 1);
        let mut epc = EpcHelper::new(&mut sim).unwrap();
        assert_eq!(epc.assign_ue_address().unwrap(), Ipv4Address::new(7, 0, 0, 2));
        assert_eq!(epc.assign_ue_address().unwrap(), Ipv4Address::new(7, 0, 0, 3));
        epc.next_ue = (1 << 24) - 2;
        assert_eq!(epc.assign_ue_address().unwrap(), Ipv4Address::new(7, 255, 255, 254));
        let e = epc.assign_ue_address().unwrap_err();
        assert!(e.to_string().contains("exhausted"), "{e}");
    }
}
