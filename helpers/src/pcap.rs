//! PCAP captures per device (ns-3 `PcapHelperForDevice::EnablePcap`): one file
//! `<prefix>-<node id>-<device index>.pcap` per device, Ethernet link type for
//! `ns3::CsmaNetDevice`, PPP for `ns3::PointToPointNetDevice`, radiotap (DLT 127) for
//! `ns3::WifiNetDevice`, nanosecond timestamps in simulated time.
//!
//! Files are written as `<name>.partial` and renamed when completed: by [`close_traces`] or, if
//! you do not call it, by the destroy event the first `enable_*` call registers
//! ([`Simulation::destroy`]). Dropping a simulation without destroying it also completes them
//! (the writer completes itself when its last sink is dropped), unless a panic is unwinding.
//!
//! [`close_traces`]: crate::close_traces

use crate::capture::{self, describe_device, DeviceInfo, DeviceKind, TraceError, TraceFile};
use crate::writer::{trace_writer, Format, Output, WriterFile};
use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_models::link::PacketType;
use iodsim_models::network::headers::EthernetHeader;
use iodsim_models::network::{LinkType, Mac48Address, Packet, PcapError, PcapWriter};
use iodsim_models::wifi::{MonitorInfo, RadiotapInfo};
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// Which frames a capture records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scope {
    /// What the device sends and what is addressed to it (unicast to it, broadcast, multicast).
    Own,
    /// Every frame the device sees on its medium.
    Promiscuous,
}

pub(crate) struct Capture {
    writer: Option<PcapWriter>,
    /// For CSMA's own-frames scope: the device's address (see `enable`).
    own_address: Option<Mac48Address>,
    /// The first write failure; later packets are not recorded and `close` reports it.
    failed: Option<PcapError>,
}

impl Capture {
    /// A capture of every frame it is given, into `writer`.
    pub(crate) fn all(writer: PcapWriter) -> Capture {
        Capture { writer: Some(writer), own_address: None, failed: None }
    }

    fn record(&mut self, time: Time, packet: &Packet) {
        if let Some(me) = self.own_address {
            let Ok(eth) = packet.peek_header::<EthernetHeader>() else { return };
            if eth.source != me && PacketType::classify(eth.destination, me) == PacketType::OtherHost {
                return;
            }
        }
        self.write(|w| w.write_packet(time, packet));
    }

    /// Writes with `write` unless an earlier write failed; the first failure is kept.
    pub(crate) fn write(&mut self, write: impl FnOnce(&mut PcapWriter) -> Result<(), PcapError>) {
        let (Some(w), None) = (self.writer.as_mut(), self.failed.as_ref()) else { return };
        if let Err(e) = write(w) {
            tracing::warn!(target: "iodsim::helpers", "{e}; later packets are not recorded");
            self.failed = Some(e);
        }
    }

    /// Stops writing and leaves the file `.partial`.
    pub(crate) fn abandon(&mut self) {
        if let Some(w) = self.writer.take() {
            w.abandon();
        }
    }
}

impl TraceFile for Capture {
    fn close(&mut self) -> Result<Option<PathBuf>, TraceError> {
        let Some(w) = self.writer.take() else { return Ok(None) };
        let path = w.close()?;
        match self.failed.take() {
            Some(e) => Err(e.into()),
            None => Ok(Some(path)),
        }
    }
}

/// Captures what `device` sends and receives (ns-3 `EnablePcap(prefix, device)` with
/// `promiscuous = false`); returns the file's final name.
///
/// Errors: the device is neither CSMA nor point-to-point ([`TraceError::UnsupportedDevice`]),
/// is on no node, or the file cannot be created.
pub fn enable_pcap(
    sim: &mut Simulation,
    device: ObjectId,
    prefix: impl AsRef<Path>,
) -> Result<PathBuf, TraceError> {
    enable(sim, device, prefix.as_ref(), Scope::Own)
}

/// Captures every frame `device` sees on its medium, also frames for other devices (ns-3
/// `EnablePcap(prefix, device, promiscuous = true)`). On a point-to-point link this is the
/// same as [`enable_pcap`].
pub fn enable_pcap_promiscuous(
    sim: &mut Simulation,
    device: ObjectId,
    prefix: impl AsRef<Path>,
) -> Result<PathBuf, TraceError> {
    enable(sim, device, prefix.as_ref(), Scope::Promiscuous)
}

/// [`enable_pcap`] on every CSMA and point-to-point device of every node, in `NodeList` and
/// `DeviceList` order (loopback devices have no capture and are skipped); returns the names.
pub fn enable_pcap_all(sim: &mut Simulation, prefix: impl AsRef<Path>) -> Result<Vec<PathBuf>, TraceError> {
    capture::supported_devices(sim, capture::SUPPORTED)
        .into_iter()
        .map(|dev| enable(sim, dev, prefix.as_ref(), Scope::Own))
        .collect()
}

fn enable(
    sim: &mut Simulation,
    device: ObjectId,
    prefix: &Path,
    scope: Scope,
) -> Result<PathBuf, TraceError> {
    let info: DeviceInfo = describe_device(sim, device)?;
    let path = info.file_path(prefix, "pcap");
    if info.kind == DeviceKind::Wifi {
        return enable_wifi(sim, &info, path);
    }
    let (link, source, own_address) = match (info.kind, scope) {
        // IMPORTANT: the CSMA device fires `Sniffer` for received frames after removing the
        // Ethernet header, while `PromiscSniffer` carries the whole frame at both transmission
        // and reception. So both CSMA scopes listen to `PromiscSniffer`; the own-frames scope
        // keeps what ns-3's `Sniffer` keeps (sent by this device, or not for another host).
        // The CSMA integration test checks received frames decode as Ethernet.
        (DeviceKind::Csma, Scope::Own) => (LinkType::Ethernet, "PromiscSniffer", Some(info.address)),
        (DeviceKind::Csma, Scope::Promiscuous) => (LinkType::Ethernet, "PromiscSniffer", None),
        // A point-to-point device sees only its own frames, with the PPP header, in `Sniffer`.
        (DeviceKind::PointToPoint, _) => (LinkType::Ppp, "Sniffer", None),
        (DeviceKind::Wifi, _) => unreachable!("handled above"),
    };
    capture::check_not_open(sim, &path)?;
    let writer = PcapWriter::create(&path, link)?;
    let shared = Rc::new(RefCell::new(Capture { writer: Some(writer), own_address, failed: None }));
    let sink_state = shared.clone();
    sim.config().connect_without_context(
        &format!("{}/{source}", info.base_path()),
        move |t, p: &Packet| {
            // Never re-entered: recording fires no trace.
            if let Ok(mut c) = sink_state.try_borrow_mut() {
                c.record(t, p);
            }
        },
    )?;
    capture::register(sim, path.clone(), shared);
    Ok(path)
}

/// A Wi-Fi capture: every PSDU the PHY sends or receives, behind a radiotap header with the
/// rate, channel and (for receptions) signal and noise, FCS computed.
fn enable_wifi(sim: &mut Simulation, info: &DeviceInfo, path: PathBuf) -> Result<PathBuf, TraceError> {
    capture::check_not_open(sim, &path)?;
    let output = Output::Pcap(Capture::all(PcapWriter::create(&path, LinkType::Ieee80211Radiotap)?));
    // Formatted and written on the simulation's trace writer thread.
    let writer = trace_writer(sim)?;
    let file = writer.borrow_mut().open(path.clone(), output);
    for source in ["MonitorSnifferTx", "MonitorSnifferRx"] {
        let writer = writer.clone();
        sim.config().connect_without_context(
            &format!("{}/Phy/{source}", info.base_path()),
            move |t, m: &MonitorInfo| {
                let info = RadiotapInfo {
                    tx: m.tx,
                    frequency_mhz: m.frequency_mhz,
                    signal_dbm: m.signal_dbm,
                    noise_dbm: m.noise_dbm,
                };
                if let Ok(mut w) = writer.try_borrow_mut() {
                    w.record(file, t, Format::Radiotap(info), &m.packet);
                }
            },
        )?;
    }
    capture::register(sim, path.clone(), Rc::new(RefCell::new(WriterFile::new(writer, file))));
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::close_traces;
    use iodsim_models::internet::{assign_addresses, install_internet_stack, UdpSocket};
    use iodsim_models::link::install_csma;
    use iodsim_models::network::{InetSocketAddress, PacketUids};
    use iodsim_models::Node;

    pub(crate) fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("iodsim-helpers-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// Records in a classic or nanosecond PCAP file (24-byte header, 16 per record).
    fn records(path: &Path) -> usize {
        let bytes = std::fs::read(path).unwrap();
        let (mut at, mut n) = (24, 0);
        while at + 16 <= bytes.len() {
            let kept = u32::from_le_bytes(bytes[at + 8..at + 12].try_into().unwrap()) as usize;
            at += 16 + kept;
            n += 1;
        }
        assert_eq!(at, bytes.len(), "whole records");
        n
    }

    /// Three hosts on a bus; host 0 sends two datagrams to host 1.
    fn bus() -> (Simulation, Vec<ObjectId>) {
        let mut sim = Simulation::new();
        let nodes: Vec<_> = (0..3).map(|_| Node::create(&mut sim).unwrap().id()).collect();
        let (devs, _) = install_csma(&mut sim, &nodes, &[], &[("DataRate", "100Mbps".into())]).unwrap();
        for &n in &nodes {
            install_internet_stack(&mut sim, n).unwrap();
        }
        let a =
            assign_addresses(&mut sim, &devs, "10.1.1.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
        let server = UdpSocket::create(&mut sim, nodes[1]).unwrap();
        UdpSocket::bind(&mut sim, server, InetSocketAddress::new(a[1], 9)).unwrap();
        let client = UdpSocket::create(&mut sim, nodes[0]).unwrap();
        let to = InetSocketAddress::new(a[1], 9);
        for k in 0..2 {
            sim.schedule(Time::from_millis(10 * (k + 1)), move |s| {
                let p = Packet::zeros(s.extension_mut::<PacketUids>(), 100);
                UdpSocket::send_to(s, client, p, to).unwrap();
            })
            .unwrap();
        }
        (sim, devs)
    }

    #[test]
    fn own_and_promiscuous_captures_on_a_bus() {
        let dir = temp_dir("pcap-scope");
        let (mut sim, devs) = bus();
        let files = enable_pcap_all(&mut sim, dir.join("bus")).unwrap();
        let names: Vec<_> =
            files.iter().map(|f| f.file_name().unwrap().to_str().unwrap().to_owned()).collect();
        assert_eq!(names, ["bus-0-0.pcap", "bus-1-0.pcap", "bus-2-0.pcap"], "loopback devices skipped");
        let promisc = enable_pcap_promiscuous(&mut sim, devs[2], dir.join("promisc")).unwrap();
        sim.run().unwrap();
        assert!(!files[0].exists() && dir.join("bus-0-0.pcap.partial").exists(), "open until closed");
        sim.destroy();
        // ARP request (broadcast), ARP reply, two datagrams.
        assert_eq!(records(&files[0]), 4);
        assert_eq!(records(&files[1]), 4);
        assert_eq!(records(&files[2]), 1, "a bystander sees only the broadcast");
        assert_eq!(records(&promisc), 4, "promiscuous: everything on the bus");
        assert!(!dir.join("bus-0-0.pcap.partial").exists());
        std::fs::remove_dir_all(dir).ok();
    }

    #[test]
    fn close_traces_completes_files_and_unsupported_devices_are_refused() {
        let dir = temp_dir("pcap-close");
        let (mut sim, devs) = bus();
        let path = enable_pcap(&mut sim, devs[0], dir.join("one")).unwrap();
        sim.run().unwrap();
        assert_eq!(close_traces(&mut sim).unwrap(), std::slice::from_ref(&path));
        assert_eq!(close_traces(&mut sim).unwrap(), Vec::<PathBuf>::new(), "closing twice is harmless");
        assert_eq!(records(&path), 4);

        let node0 = sim.root(iodsim_models::node::NODE_LIST)[0];
        let loopback = sim.get::<Node>(node0).unwrap().devices()[1];
        let e = enable_pcap(&mut sim, loopback, dir.join("lo")).unwrap_err();
        assert!(matches!(e, TraceError::UnsupportedDevice { type_name: "ns3::LoopbackNetDevice", .. }));
        let text = e.to_string();
        assert!(text.contains("ns3::CsmaNetDevice, ns3::PointToPointNetDevice"), "{text}");
        let lone = sim.create::<iodsim_models::link::CsmaNetDevice>().unwrap().id();
        assert!(matches!(enable_pcap(&mut sim, lone, dir.join("x")), Err(TraceError::NotInstalled { .. })));
        let again = enable_pcap(&mut sim, devs[1], dir.join("one")).unwrap();
        let e = enable_pcap(&mut sim, devs[1], dir.join("one")).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("trace {} is already being written by this simulation", again.display())
        );
        let e = enable_pcap(&mut sim, devs[1], dir.join("missing-dir/x")).unwrap_err();
        assert!(e.to_string().contains("cannot create the file"), "{e}");
        std::fs::remove_dir_all(dir).ok();
    }
}
