//! ns-3 ASCII traces per device (ns-3 `AsciiTraceHelperForDevice::EnableAscii`): the
//! `+ - r d` lines of one device in `<prefix>-<node id>-<device index>.tr`, each with the ns-3
//! path of the trace source as its context.
//!
//! | line | ns-3 source (the context printed) | CSMA | point-to-point |
//! |---|---|---|---|
//! | `+` | `.../$ns3::<Device>/TxQueue/Enqueue` | yes | yes |
//! | `-` | `.../$ns3::<Device>/TxQueue/Dequeue` | yes | yes |
//! | `d` | `.../$ns3::<Device>/TxQueue/Drop` | yes | yes |
//! | `r` | `.../$ns3::<Device>/MacRx` | whole frame | without the PPP header |
//! | `d` | `.../$ns3::<Device>/PhyRxDrop` | | yes |
//!
//! Two differences of our devices from ns-3's are absorbed here so the lines are ns-3's:
//! - ns-3 puts *every* packet through the transmit queue (enqueue, then dequeue at once when
//!   the device is idle); our devices hand a packet that finds the device idle straight to the
//!   wire without touching the queue. A packet announced by `MacTx` that is neither enqueued
//!   nor dropped by the queue went straight out, so it gets its `+` and `-` lines at its `MacTx`
//!   time, written before the device's next line.
//! - ns-3's CSMA `MacRx` carries the whole frame; ours fires after the Ethernet header is
//!   removed. The `r` line of a CSMA device is taken from `PhyRxEnd` (the whole frame) for
//!   frames not addressed to another host, which is when ns-3 fires `MacRx`.
//!
//! Files are completed (flushed, renamed from `<name>.partial`) by [`close_traces`] or the
//! destroy event registered by the first `enable_*` call, as for PCAP files.
//!
//! [`close_traces`]: crate::close_traces

use crate::capture::{self, describe_device, DeviceKind, TraceError, TraceFile};
use crate::writer::{trace_writer, Format, Output, WriterFile};
use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_models::link::PacketType;
use iodsim_models::network::ascii::{ascii_trace_line, packet_summary, AsciiEvent, FirstHeader};
use iodsim_models::network::headers::EthernetHeader;
use iodsim_models::network::{Mac48Address, Packet};
use iodsim_models::wifi::MonitorInfo;
use std::cell::RefCell;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// Bytes buffered per trace file: a trace line is ~300 bytes, and a write call per 8 KiB (the
/// default) was a measurable share of a traced run.
pub(crate) const TRACE_BUFFER: usize = 1 << 16;

/// One text file completed by renaming from `<name>.partial`.
pub(crate) struct TextFile {
    path: PathBuf,
    partial: PathBuf,
    out: Option<BufWriter<File>>,
    failed: Option<std::io::Error>,
}

impl TextFile {
    pub(crate) fn create(path: PathBuf) -> Result<TextFile, TraceError> {
        let mut partial = path.clone().into_os_string();
        partial.push(".partial");
        let partial = PathBuf::from(partial);
        let file = File::create(&partial).map_err(|source| TraceError::Io {
            path: partial.clone(),
            action: "create the file",
            source,
        })?;
        Ok(TextFile { path, partial, out: Some(BufWriter::with_capacity(TRACE_BUFFER, file)), failed: None })
    }

    pub(crate) fn line(&mut self, line: &str) {
        let (Some(out), None) = (self.out.as_mut(), self.failed.as_ref()) else { return };
        if let Err(e) = out.write_all(line.as_bytes()).and_then(|()| out.write_all(b"\n")) {
            tracing::warn!(target: "iodsim::helpers", "trace {}: {e}; later lines are not written", self.partial.display());
            self.failed = Some(e);
        }
    }

    /// Stops writing and leaves the `.partial` file as it is, not completed.
    pub(crate) fn abandon(&mut self) {
        self.out.take();
    }

    pub(crate) fn close(&mut self) -> Result<Option<PathBuf>, TraceError> {
        let Some(out) = self.out.take() else { return Ok(None) };
        let io = |action, source| TraceError::Io { path: self.partial.clone(), action, source };
        if let Some(e) = self.failed.take() {
            return Err(io("write a line", e));
        }
        let file = out.into_inner().map_err(|e| io("flush the file", e.into_error()))?;
        // Renamed, not synced: see `AtomicFile::commit` in iodsim-scenarios.
        drop(file);
        std::fs::rename(&self.partial, &self.path).map_err(|e| io("rename the file to its final name", e))?;
        Ok(Some(self.path.clone()))
    }
}

impl Drop for TextFile {
    /// Completes the file unless a panic is unwinding (then the `.partial` file stays).
    fn drop(&mut self) {
        if self.out.is_some() && !std::thread::panicking() {
            if let Err(e) = self.close() {
                tracing::warn!(target: "iodsim::helpers", "{e}");
            }
        }
    }
}

/// The devices the link-level ASCII traces support (Wi-Fi devices have their PHY trace,
/// [`enable_wifi_ascii`]).
const WIRED: &[&str] = &["ns3::CsmaNetDevice", "ns3::PointToPointNetDevice"];

/// The trace state of one device: its file and the packet announced by `MacTx` whose fate
/// (queued, dropped, or sent at once) is not known yet.
struct DeviceTrace {
    file: TextFile,
    kind: DeviceKind,
    base: String,
    address: Mac48Address,
    pending: Option<(Time, Packet)>,
}

impl DeviceTrace {
    fn write(&mut self, event: AsciiEvent, time: Time, source: &str, packet: &Packet, first: FirstHeader) {
        let context = format!("{}/{source}", self.base);
        self.file.line(&ascii_trace_line(event, time, &context, &packet_summary(first, packet)));
    }

    fn link_first(&self) -> FirstHeader {
        match self.kind {
            DeviceKind::Csma => FirstHeader::Ethernet { trailer: true },
            DeviceKind::PointToPoint | DeviceKind::Wifi => FirstHeader::Ppp,
        }
    }

    /// The pending packet went straight to the wire: ns-3 enqueued and dequeued it at once.
    fn flush(&mut self) {
        if let Some((t, p)) = self.pending.take() {
            let first = self.link_first();
            self.write(AsciiEvent::Enqueue, t, "TxQueue/Enqueue", &p, first);
            self.write(AsciiEvent::Dequeue, t, "TxQueue/Dequeue", &p, first);
        }
    }

    /// Forgets the pending packet if `p` is it (the queue took or refused it); else flushes.
    fn settle(&mut self, p: &Packet) {
        if self.pending.as_ref().is_some_and(|(_, q)| q.uid() == p.uid()) {
            self.pending = None;
        } else {
            self.flush();
        }
    }

    fn on(&mut self, event: Event, t: Time, p: &Packet) {
        let first = self.link_first();
        match event {
            Event::MacTx => {
                self.flush();
                self.pending = Some((t, p.clone()));
            }
            Event::MacTxDrop => {
                if self.pending.as_ref().is_some_and(|(_, q)| q.uid() == p.uid()) {
                    self.pending = None;
                }
            }
            Event::Enqueue => {
                self.settle(p);
                self.write(AsciiEvent::Enqueue, t, "TxQueue/Enqueue", p, first);
            }
            Event::QueueDrop => {
                self.settle(p);
                self.write(AsciiEvent::Drop, t, "TxQueue/Drop", p, first);
            }
            Event::Dequeue => {
                self.flush();
                self.write(AsciiEvent::Dequeue, t, "TxQueue/Dequeue", p, first);
            }
            Event::PhyTxBegin => self.flush(),
            Event::CsmaRxEnd => {
                self.flush();
                let Ok(eth) = p.peek_header::<EthernetHeader>() else { return };
                if PacketType::classify(eth.destination, self.address) != PacketType::OtherHost {
                    self.write(AsciiEvent::Receive, t, "MacRx", p, first);
                }
            }
            Event::PppMacRx => {
                self.flush();
                self.write(AsciiEvent::Receive, t, "MacRx", p, FirstHeader::Ipv4);
            }
            Event::PppRxDrop => {
                self.flush();
                self.write(AsciiEvent::Drop, t, "PhyRxDrop", p, first);
            }
        }
    }
}

impl TraceFile for DeviceTrace {
    fn close(&mut self) -> Result<Option<PathBuf>, TraceError> {
        self.flush();
        self.file.close()
    }
}

/// What a connected trace source means for the ASCII lines.
#[derive(Clone, Copy, Debug)]
enum Event {
    MacTx,
    MacTxDrop,
    Enqueue,
    Dequeue,
    QueueDrop,
    PhyTxBegin,
    CsmaRxEnd,
    PppMacRx,
    PppRxDrop,
}

/// Writes the ns-3 ASCII trace of `device` (CSMA or point-to-point) to
/// `<prefix>-<node id>-<device index>.tr`; returns the file's final name.
///
/// Errors: unsupported device type, device on no node, file not creatable, or a trace source
/// that cannot be connected.
pub fn enable_ascii(
    sim: &mut Simulation,
    device: ObjectId,
    prefix: impl AsRef<Path>,
) -> Result<PathBuf, TraceError> {
    let info = describe_device(sim, device)?;
    if info.kind == DeviceKind::Wifi {
        return Err(TraceError::UnsupportedDevice { device, type_name: info.type_name, supported: WIRED });
    }
    let path = info.file_path(prefix.as_ref(), "tr");
    let base = info.base_path();
    let mut sources = vec![
        ("MacTx", Event::MacTx),
        ("MacTxDrop", Event::MacTxDrop),
        ("TxQueue/Enqueue", Event::Enqueue),
        ("TxQueue/Dequeue", Event::Dequeue),
        ("TxQueue/Drop", Event::QueueDrop),
        ("PhyTxBegin", Event::PhyTxBegin),
    ];
    match info.kind {
        DeviceKind::Csma => sources.push(("PhyRxEnd", Event::CsmaRxEnd)),
        DeviceKind::PointToPoint => {
            sources.extend([("MacRx", Event::PppMacRx), ("PhyRxDrop", Event::PppRxDrop)]);
        }
        DeviceKind::Wifi => unreachable!("refused above"),
    }
    capture::check_not_open(sim, &path)?;
    let file = TextFile::create(path.clone())?;
    let shared = Rc::new(RefCell::new(DeviceTrace {
        file,
        kind: info.kind,
        base: base.clone(),
        address: info.address,
        pending: None,
    }));
    for (source, event) in sources {
        let state = shared.clone();
        sim.config().connect_without_context(&format!("{base}/{source}"), move |t, p: &Packet| {
            // Never re-entered: writing a line fires no trace.
            if let Ok(mut d) = state.try_borrow_mut() {
                d.on(event, t, p);
            }
        })?;
    }
    capture::register(sim, path.clone(), shared);
    Ok(path)
}

/// The Wi-Fi PHY ASCII trace of `device` (ns-3 `YansWifiPhyHelper::EnableAscii`) into `path`:
/// `t <time> <context>/Phy/State/Tx <mode> <packet>` for each PSDU sent and
/// `r <time> <mode> <context>/Phy/State/RxOk <packet>` for each PSDU received, the packet in
/// ns-3's print format ([`psdu_text`](iodsim_models::wifi::psdu_text)).
pub fn enable_wifi_ascii(
    sim: &mut Simulation,
    device: ObjectId,
    path: impl Into<PathBuf>,
) -> Result<PathBuf, TraceError> {
    let info = describe_device(sim, device)?;
    if info.kind != DeviceKind::Wifi {
        return Err(TraceError::UnsupportedDevice {
            device,
            type_name: info.type_name,
            supported: &["ns3::WifiNetDevice"],
        });
    }
    let path = path.into();
    capture::check_not_open(sim, &path)?;
    let base = info.base_path();
    let output = Output::Text {
        file: TextFile::create(path.clone())?,
        tx_context: format!("{base}/Phy/State/Tx"),
        rx_context: format!("{base}/Phy/State/RxOk"),
    };
    // Formatted and written on the simulation's trace writer thread.
    let writer = trace_writer(sim)?;
    let file = writer.borrow_mut().open(path.clone(), output);
    for (source, tx) in [("MonitorSnifferTx", true), ("MonitorSnifferRx", false)] {
        let writer = writer.clone();
        sim.config().connect_without_context(
            &format!("{base}/Phy/{source}"),
            move |t, m: &MonitorInfo| {
                if let Ok(mut w) = writer.try_borrow_mut() {
                    w.record(file, t, Format::PhyLine { tx, mode: m.tx.mode }, &m.packet);
                }
            },
        )?;
    }
    capture::register(sim, path.clone(), Rc::new(RefCell::new(WriterFile::new(writer, file))));
    Ok(path)
}

/// [`enable_ascii`] on every CSMA and point-to-point device of every node (loopback devices are
/// skipped); returns the names.
pub fn enable_ascii_all(sim: &mut Simulation, prefix: impl AsRef<Path>) -> Result<Vec<PathBuf>, TraceError> {
    capture::supported_devices(sim, WIRED)
        .into_iter()
        .map(|dev| enable_ascii(sim, dev, prefix.as_ref()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use iodsim_models::link::install_point_to_point;
    use iodsim_models::network::headers::ether_type;
    use iodsim_models::network::PacketUids;
    use iodsim_models::Node;

    #[test]
    fn packets_sent_at_once_get_enqueue_and_dequeue_lines_and_queue_drops_are_d() {
        let dir = std::env::temp_dir().join(format!("iodsim-helpers-ascii-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut sim = Simulation::new();
        let [a, b] = [(); 2].map(|_| Node::create(&mut sim).unwrap().id());
        let (da, _, _) = install_point_to_point(
            &mut sim,
            a,
            b,
            &[("DataRate", "8Mbps".into())],
            &[("Delay", "1ms".into())],
        )
        .unwrap();
        sim.config().set("/NodeList/0/DeviceList/0/TxQueue/MaxSize", "1p").unwrap();
        let files = enable_ascii_all(&mut sim, dir.join("p2p")).unwrap();
        sim.schedule(Time::from_secs(1), move |s| {
            for _ in 0..3 {
                let p = Packet::zeros(s.extension_mut::<PacketUids>(), 998);
                iodsim_models::link::send(s, da, p, Mac48Address::BROADCAST, ether_type::IPV4).unwrap();
            }
        })
        .unwrap();
        sim.run().unwrap();
        sim.destroy();
        let text = std::fs::read_to_string(&files[0]).unwrap();
        let heads: Vec<String> =
            text.lines().map(|l| l.split(' ').take(3).collect::<Vec<_>>().join(" ")).collect();
        let q = "/NodeList/0/DeviceList/0/$ns3::PointToPointNetDevice/TxQueue";
        assert_eq!(
            heads,
            [
                format!("+ 1 {q}/Enqueue"),
                format!("- 1 {q}/Dequeue"),
                format!("+ 1 {q}/Enqueue"),
                format!("d 1 {q}/Drop"),
                format!("- 1.001 {q}/Dequeue"),
            ],
            "{text}"
        );
        assert!(
            text.lines()
                .all(|l| l
                    .ends_with("ns3::PppHeader (Point-to-Point Protocol: IP (0x0021)) Payload (size=998)"))
        );
        // The receiver's two frames (not IPv4 inside: the summary stops at the payload).
        let rx = std::fs::read_to_string(&files[1]).unwrap();
        let times: Vec<&str> = rx.lines().map(|l| l.split(' ').nth(1).unwrap()).collect();
        assert_eq!(times, ["1.002", "1.003"], "{rx}");
        assert!(rx.lines().all(|l| l.starts_with("r ") && l.contains("$ns3::PointToPointNetDevice/MacRx ")));
        std::fs::remove_dir_all(dir).ok();
    }
}
