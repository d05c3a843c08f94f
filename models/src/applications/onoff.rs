//! `ns3::OnOffApplication`: sends at `DataRate` during ON periods and is silent during OFF
//! periods, their lengths drawn from random variables.

use super::{stop_udp_sender, udp_socket, AppCore, Application};
use crate::internet::UdpSocket;
use crate::network::address::INET_SOCKET_ADDRESS;
use crate::network::{InetSocketAddress, Packet, PacketUids};
use iodsim_core::random::RandomVariable;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    register_type, AttrKind, DataRate, EventId, Object, ObjectId, ObjectType, Simulation, Time,
    TracedCallback, Unit,
};

/// The on-off source (UDP).
#[derive(Debug)]
pub struct OnOffApplication {
    app: AppCore,
    rate: DataRate,
    size: u32,
    remote: InetSocketAddress,
    on_time: Option<RandomVariable>,
    off_time: Option<RandomVariable>,
    max_bytes: u64,
    socket: Option<ObjectId>,
    sent_bytes: u64,
    /// When the current ON period ends.
    on_until: Time,
    next: Option<EventId>,
    tx: TracedCallback<Packet>,
}

impl Default for OnOffApplication {
    fn default() -> Self {
        OnOffApplication {
            app: AppCore::default(),
            rate: DataRate::from_bps(500_000),
            size: 512,
            remote: InetSocketAddress::default(),
            on_time: None,
            off_time: None,
            max_bytes: 0,
            socket: None,
            sent_bytes: 0,
            on_until: Time::ZERO,
            next: None,
            tx: TracedCallback::default(),
        }
    }
}

impl Object for OnOffApplication {}

impl ObjectType for OnOffApplication {
    const NAME: &'static str = "ns3::OnOffApplication";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Sends at a constant rate during ON periods, nothing during OFF periods.")
            .group("Applications")
            .parent::<dyn Application>()
            .implements::<dyn Application>(|a| a, |a| a)
            .attr_text(
                "DataRate",
                "Rate while ON.",
                AttrKind::DataRate,
                "500kbps",
                |a| a.rate,
                |a, v| a.rate = v,
            )
            .attr(
                "PacketSize",
                "Payload bytes of each packet.",
                AttrKind::uint32(Unit::Byte).min(1.0).max(65507.0),
                512u32,
                |a| a.size,
                |a, v| a.size = v,
            )
            .attr(
                "Remote",
                "Destination address and port.",
                AttrKind::Custom(&INET_SOCKET_ADDRESS),
                InetSocketAddress::default(),
                |a| a.remote,
                |a, v| a.remote = v,
            )
            .attr_text(
                "OnTime",
                "Length of an ON period (s).",
                AttrKind::Random,
                "ns3::ConstantRandomVariable[Constant=1.0]",
                |a| a.on_time.clone().expect("set at construction"),
                |a, v| a.on_time = Some(v),
            )
            .attr_text(
                "OffTime",
                "Length of an OFF period (s).",
                AttrKind::Random,
                "ns3::ConstantRandomVariable[Constant=1.0]",
                |a| a.off_time.clone().expect("set at construction"),
                |a, v| a.off_time = Some(v),
            )
            .attr(
                "MaxBytes",
                "Stop after this many bytes (0: no limit).",
                AttrKind::uint(Unit::Byte),
                0u64,
                |a| a.max_bytes,
                |a, v| a.max_bytes = v,
            )
            .trace("Tx", "A packet was sent.", |a| &mut a.tx)
    }
}
register_type!(OnOffApplication);

impl Application for OnOffApplication {
    fn app(&self) -> &AppCore {
        &self.app
    }
    fn app_mut(&mut self) -> &mut AppCore {
        &mut self.app
    }
    fn start(&mut self, me: ObjectId, sim: &mut Simulation) {
        let Some(sock) = udp_socket(sim, &self.app, me, "OnOffApplication") else { return };
        let _ = UdpSocket::connect(sim, sock, self.remote);
        self.socket = Some(sock);
        self.begin_on(me, sim);
    }
    fn stop(&mut self, _me: ObjectId, sim: &mut Simulation) {
        stop_udp_sender(sim, &mut self.next, &mut self.socket);
    }
}

fn seconds(v: &mut Option<RandomVariable>) -> Time {
    Time::from_secs_f64(v.as_mut().map_or(1.0, RandomVariable::value).max(0.0))
}

impl OnOffApplication {
    /// Bytes sent so far.
    pub fn sent_bytes(&self) -> u64 {
        self.sent_bytes
    }

    fn begin_on(&mut self, me: ObjectId, sim: &mut Simulation) {
        self.on_until = sim.now() + seconds(&mut self.on_time);
        self.next = sim.schedule_call(Time::ZERO, Self::send_one, me, 0).ok();
    }

    fn send_one(sim: &mut Simulation, me: ObjectId, _: u64) {
        let _ = sim.with::<OnOffApplication, _>(me, |a, sim| {
            let now = sim.now();
            if a.max_bytes > 0 && a.sent_bytes >= a.max_bytes {
                return;
            }
            if now >= a.on_until {
                let off = seconds(&mut a.off_time);
                a.next = sim
                    .schedule(off, move |s| {
                        let _ = s.with::<OnOffApplication, _>(me, |a, s| a.begin_on(me, s));
                    })
                    .ok();
                return;
            }
            let Some(sock) = a.socket else { return };
            let packet = Packet::zeros(sim.extension_mut::<PacketUids>(), a.size as usize);
            a.tx.fire(now, &packet);
            if UdpSocket::send(sim, sock, packet).is_ok() {
                a.sent_bytes += u64::from(a.size);
            }
            // The next packet leaves when this one would have been serialised at the rate.
            let gap = a.rate.tx_time(u64::from(a.size));
            a.next = sim.schedule_call(gap, Self::send_one, me, 0).ok();
        });
    }
}
