//! One Wi-Fi cell under load, for fidelity checks against ns-3 and analytical models: an access
//! point and N stations on a circle around it, each station sending UDP datagrams to the AP at
//! a steady offered rate. The report gives the goodput at the AP in a measuring window, the data
//! frames the stations sent in it (attempts), how many of them the AP received, and the data
//! modes used. `docs/ns3-comparison/wifi_cell.cc` builds the same cell in ns-3 (same options,
//! same printout), so that the two can be compared line by line.
//!
//! ```
//! use iodsim_core::Simulation;
//! use iodsim_helpers::wifi_cell::{Loss, RateControl, WifiCell};
//!
//! let cell = WifiCell {
//!     stations: 2,
//!     rate_control: RateControl::Constant("DsssRate1Mbps".into()),
//!     stop_s: 2.5,
//!     ..WifiCell::new("802.11b".parse().unwrap())
//! };
//! let mut sim = Simulation::with_seed(1, 1);
//! let counts = cell.build(&mut sim).unwrap();
//! sim.run().unwrap();
//! let report = counts.report(&cell);
//! assert!(report.goodput_mbps > 0.7 && report.attempts >= report.received);
//! assert_eq!(cell.loss, Loss::LogDistance);
//! ```

use iodsim_core::attribute::{AttrValue, Vector};
use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_models::internet::{assign_addresses, install_internet_stack, Datagram, UdpSocket};
use iodsim_models::mobility::MobilityModel;
use iodsim_models::network::{InetSocketAddress, Ipv4Address, Mac48Address, Packet, PacketUids};
use iodsim_models::wifi::{
    install_wifi, FrameKind, MonitorInfo, WifiConfig, WifiInstallError, WifiMacHeader, WifiMode, WifiPhyBand,
    WifiPhyStandard, YansWifiChannel,
};
use iodsim_models::Node;
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::fmt;
use std::rc::Rc;

/// The station manager of every device.
#[derive(Clone, Debug, PartialEq)]
pub enum RateControl {
    /// `ns3::ConstantRateWifiManager` with this `DataMode` and `ControlMode`.
    Constant(String),
    /// `ns3::IdealWifiManager` with its defaults.
    Ideal,
    /// `ns3::MinstrelWifiManager` with its defaults.
    Minstrel,
    /// `ns3::MinstrelHtWifiManager` with its defaults.
    MinstrelHt,
}

/// The propagation loss of the channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Loss {
    /// `ns3::LogDistancePropagationLossModel` with its defaults (`YansWifiChannelHelper::Default`).
    LogDistance,
    /// `ns3::FriisPropagationLossModel` at [`WifiCell::frequency_hz`] (by default the centre of
    /// the band's first channel: 2412 or 5180 MHz).
    Friis,
}

/// What the cell is; the options of `wifi_cell.cc` by the same names.
#[derive(Clone, Debug)]
pub struct WifiCell {
    /// Standard and band (`--standard`).
    pub standard: WifiPhyStandard,
    /// Channel width in MHz, 0 for the standard's default (`--width`).
    pub width_mhz: u16,
    /// Station manager (`--manager`, `--mode`).
    pub rate_control: RateControl,
    /// Stations (`--n`).
    pub stations: usize,
    /// Their distance from the AP in metres (`--distance`).
    pub distance_m: f64,
    /// Offered load per station in bit/s (`--rate`).
    pub offered_bps: f64,
    /// UDP payload in bytes (`--size`).
    pub payload: usize,
    /// `RtsCtsThreshold` of every station manager (`--rts`).
    pub rts_threshold: u32,
    /// Propagation loss (`--loss`).
    pub loss: Loss,
    /// The Friis model's frequency in Hz, 0 for the band's first channel (`--frequency`).
    pub frequency_hz: f64,
    /// `MaxQueueDelay` of every MAC, in milliseconds (`--maxdelay`).
    pub max_queue_delay_ms: f64,
    /// The measuring window in seconds (`--start`, `--stop`); traffic stops at its end.
    pub start_s: f64,
    /// End of the window.
    pub stop_s: f64,
}

impl WifiCell {
    /// One station 10 m away offering 1.65 Mb/s of 1000-byte datagrams, constant rate at the
    /// standard's lowest mode, log-distance loss, window 2-6 s: `wifi_cell.cc`'s defaults.
    pub fn new(standard: WifiPhyStandard) -> WifiCell {
        let lowest = if standard.band() == WifiPhyBand::Band2_4GHz && standard.standard().label() != "802.11n"
        {
            "DsssRate1Mbps"
        } else {
            "OfdmRate6Mbps"
        };
        WifiCell {
            standard,
            width_mhz: 0,
            rate_control: RateControl::Constant(lowest.into()),
            stations: 1,
            distance_m: 10.0,
            offered_bps: 1.65e6,
            payload: 1000,
            rts_threshold: 65535,
            loss: Loss::LogDistance,
            frequency_hz: 0.0,
            max_queue_delay_ms: 500.0,
            start_s: 2.0,
            stop_s: 6.0,
        }
    }

    /// Builds the cell in `sim` (empty, at time zero); the traffic starts at 1 s and the run
    /// stops 10 ms after the window. Read the outcome from the returned counts after the run.
    pub fn build(&self, sim: &mut Simulation) -> Result<CellCounts, WifiInstallError> {
        let ap = node_at(sim, Vector::new(0.0, 0.0, 0.0))?;
        let stations: Vec<ObjectId> = (0..self.stations)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / self.stations as f64;
                node_at(sim, Vector::new(self.distance_m * a.cos(), self.distance_m * a.sin(), 0.0))
            })
            .collect::<Result<_, _>>()?;
        let channel = self.channel(sim)?;
        let ssid = AttrValue::String("cell".into());
        let cfg = |mac: &str| self.config(mac).mac_attr("Ssid", ssid.clone());
        let ap_device = install_wifi(sim, &[ap], channel, &cfg("ns3::ApWifiMac"))?;
        let devices = install_wifi(sim, &stations, channel, &cfg("ns3::StaWifiMac"))?;
        for &n in std::iter::once(&ap).chain(&stations) {
            install_internet_stack(sim, n).map_err(|e| WifiInstallError::Phy(e.to_string()))?;
        }
        let all: Vec<ObjectId> = ap_device.iter().chain(&devices).copied().collect();
        let addresses =
            assign_addresses(sim, &all, Ipv4Address::new(10, 1, 0, 0), "/16".parse().expect("mask"))
                .map_err(|e| WifiInstallError::Phy(e.to_string()))?;
        let counts = CellCounts::default();
        counts.connect(sim, self)?;
        let server = InetSocketAddress::new(addresses[0], 9);
        let socket = UdpSocket::create(sim, ap).map_err(|e| WifiInstallError::Phy(e.to_string()))?;
        UdpSocket::bind(sim, socket, InetSocketAddress::new(Ipv4Address::ANY, 9))
            .and_then(|_| UdpSocket::set_recv_callback(sim, socket, socket, received))
            .map_err(|e| WifiInstallError::Phy(e.to_string()))?;
        let interval = Time::from_secs_f64(self.payload as f64 * 8.0 / self.offered_bps);
        *sim.extension_mut::<Traffic>() = Traffic {
            server,
            interval,
            payload: self.payload,
            stop: Time::from_secs_f64(self.stop_s),
            counts: Some(counts.clone()),
        };
        for (i, &node) in stations.iter().enumerate() {
            let client = UdpSocket::create(sim, node).map_err(|e| WifiInstallError::Phy(e.to_string()))?;
            let start = Time::from_secs(1) + Time::from_millis(i as i64);
            sim.schedule_call(start, send_one, client, 0).expect("a positive delay");
        }
        sim.stop_at(Time::from_secs_f64(self.stop_s) + Time::from_millis(10)).expect("in the future");
        Ok(counts)
    }

    fn channel(&self, sim: &mut Simulation) -> Result<ObjectId, WifiInstallError> {
        Ok(match self.loss {
            Loss::LogDistance => YansWifiChannel::create_default(sim)?,
            Loss::Friis => {
                let band = if self.standard.band() == WifiPhyBand::Band2_4GHz { 2.412e9 } else { 5.18e9 };
                let hz = if self.frequency_hz > 0.0 { self.frequency_hz } else { band };
                let loss =
                    sim.create_by_name("ns3::FriisPropagationLossModel", &[("Frequency", hz.into())])?;
                let delay = sim.create_by_name("ns3::ConstantSpeedPropagationDelayModel", &[])?;
                YansWifiChannel::with_models(sim, loss, delay)?
            }
        })
    }

    fn config(&self, mac: &str) -> WifiConfig {
        let delay = Time::from_secs_f64(self.max_queue_delay_ms / 1e3);
        let mut cfg = WifiConfig::new(self.standard, mac).mac_attr("MaxQueueDelay", AttrValue::Time(delay));
        if self.width_mhz != 0 {
            let settings = format!("{{0, {}, {}, 0}}", self.width_mhz, band_name(self.standard.band()));
            cfg = cfg.phy_attr("ChannelSettings", settings.as_str());
        }
        let rts = ("RtsCtsThreshold".to_string(), AttrValue::Uint(u64::from(self.rts_threshold)));
        match &self.rate_control {
            RateControl::Constant(mode) => {
                let mode = AttrValue::Custom(Box::new(mode.parse::<WifiMode>().expect("a mode name")));
                let attrs = vec![("DataMode".into(), mode.clone()), ("ControlMode".into(), mode), rts];
                cfg.manager("ns3::ConstantRateWifiManager", attrs)
            }
            RateControl::Ideal => cfg.manager("ns3::IdealWifiManager", vec![rts]),
            RateControl::Minstrel => cfg.manager("ns3::MinstrelWifiManager", vec![rts]),
            RateControl::MinstrelHt => cfg.manager("ns3::MinstrelHtWifiManager", vec![rts]),
        }
    }
}

fn band_name(band: WifiPhyBand) -> &'static str {
    match band {
        WifiPhyBand::Band2_4GHz => "BAND_2_4GHZ",
        WifiPhyBand::Band6GHz => "BAND_6GHZ",
        _ => "BAND_5GHZ",
    }
}

fn node_at(sim: &mut Simulation, p: Vector) -> Result<ObjectId, WifiInstallError> {
    let n = Node::create(sim)?.id();
    let m = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[])?;
    let now = sim.now();
    sim.get_as_mut::<dyn MobilityModel>(m)?.set_position(now, p);
    sim.aggregate(n, m).map_err(|e| WifiInstallError::Phy(e.to_string()))?;
    Ok(n)
}

/// What the cell's events share: where the datagrams go, how often, and the counts.
#[derive(Default)]
struct Traffic {
    server: InetSocketAddress,
    interval: Time,
    payload: usize,
    stop: Time,
    counts: Option<CellCounts>,
}

fn send_one(sim: &mut Simulation, client: ObjectId, _: u64) {
    let t = sim.extension_mut::<Traffic>();
    let (to, interval, payload, stop) = (t.server, t.interval, t.payload, t.stop);
    let p = Packet::zeros(sim.extension_mut::<PacketUids>(), payload);
    // A station not yet associated refuses the datagram, as ns-3's does.
    let _ = UdpSocket::send_to(sim, client, p, to);
    if sim.now() + interval < stop {
        sim.schedule_call(interval, send_one, client, 0).expect("a positive delay");
    }
}

fn received(sim: &mut Simulation, _: ObjectId, _: Datagram) {
    let now = sim.now();
    if let Some(c) = &sim.extension::<Traffic>().and_then(|t| t.counts.clone()) {
        c.0.borrow_mut().datagram(now);
    }
}

/// What the cell counts while it runs (shared with the trace sinks).
#[derive(Clone, Default)]
pub struct CellCounts(Rc<RefCell<Counts>>);

#[derive(Default)]
struct Counts {
    window: (Time, Time),
    datagrams: u64,
    attempts: u64,
    received: u64,
    modes: BTreeMap<String, u64>,
}

impl Counts {
    fn in_window(&self, t: Time) -> bool {
        t >= self.window.0 && t < self.window.1
    }
    fn datagram(&mut self, t: Time) {
        if self.in_window(t) {
            self.datagrams += 1;
        }
    }
}

/// Whether a PSDU is a data frame.
fn is_data(p: &Packet) -> bool {
    p.peek_header::<WifiMacHeader>().is_ok_and(|h| h.kind.is_data())
}

impl CellCounts {
    fn connect(&self, sim: &mut Simulation, cell: &WifiCell) -> Result<(), WifiInstallError> {
        self.0.borrow_mut().window = (Time::from_secs_f64(cell.start_s), Time::from_secs_f64(cell.stop_s));
        let phys = "/NodeList/*/DeviceList/*/$ns3::WifiNetDevice/Phy";
        let counts = self.0.clone();
        let tx = move |path: &str, t: Time, m: &MonitorInfo| {
            let mut c = counts.borrow_mut();
            if !path.starts_with("/NodeList/0/") && c.in_window(t) && is_data(&m.packet) {
                c.attempts += 1;
                *c.modes.entry(m.tx.mode.to_string()).or_default() += 1;
            }
        };
        let counts = self.0.clone();
        let rx = move |t: Time, m: &MonitorInfo| {
            let mut c = counts.borrow_mut();
            if c.in_window(t) && is_data(&m.packet) {
                c.received += 1;
            }
        };
        let mut config = sim.config();
        let error = |e: iodsim_core::config::ConfigError| WifiInstallError::Phy(e.to_string());
        config.connect(&format!("{phys}/MonitorSnifferTx"), tx).map_err(error)?;
        config
            .connect_without_context("/NodeList/0/DeviceList/0/$ns3::WifiNetDevice/Phy/MonitorSnifferRx", rx)
            .map_err(error)?;
        Ok(())
    }

    /// The outcome, once the run is over.
    pub fn report(&self, cell: &WifiCell) -> CellReport {
        let c = self.0.borrow();
        let seconds = cell.stop_s - cell.start_s;
        CellReport {
            goodput_mbps: (c.datagrams * cell.payload as u64) as f64 * 8.0 / seconds / 1e6,
            attempts: c.attempts,
            received: c.received,
            modes: c.modes.clone(),
        }
    }
}

/// What `wifi_cell.cc` prints, measured here.
#[derive(Clone, Debug, PartialEq)]
pub struct CellReport {
    /// UDP payload received by the AP in the window, Mb/s.
    pub goodput_mbps: f64,
    /// Data frames the stations sent in the window (first transmissions and retries).
    pub attempts: u64,
    /// Data frames the AP received correctly in the window.
    pub received: u64,
    /// Data frames sent per mode.
    pub modes: BTreeMap<String, u64>,
}

impl CellReport {
    /// 1 − received / attempts: the share of attempts lost, collisions when the links are
    /// clean.
    pub fn collision_probability(&self) -> f64 {
        if self.attempts == 0 {
            0.0
        } else {
            1.0 - self.received as f64 / self.attempts as f64
        }
    }

    /// The mode with the most data frames.
    pub fn most_used_mode(&self) -> Option<&str> {
        self.modes.iter().max_by_key(|(_, n)| **n).map(|(m, _)| m.as_str())
    }
}

impl fmt::Display for CellReport {
    /// The lines `wifi_cell.cc` prints.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "goodput_mbps {}", self.goodput_mbps)?;
        writeln!(f, "attempts {}", self.attempts)?;
        writeln!(f, "received {}", self.received)?;
        writeln!(f, "collision_probability {}", self.collision_probability())?;
        for (m, n) in &self.modes {
            writeln!(f, "mode {m} {n}")?;
        }
        Ok(())
    }
}

/// The association storm of `docs/ns3-comparison/wifi_assoc.cc`: `stations` stations and one AP
/// start together at t = 0 with paper_s1's Wi-Fi settings (802.11n at 2.4 GHz,
/// `ConstantRateWifiManager` at `DsssRate1Mbps`, Friis loss at 2412 MHz, default MAC attributes,
/// passive scanning), the stations on a circle of `distance_m` around the AP; run for `stop_s`.
#[derive(Clone, Debug)]
pub struct AssociationStorm {
    /// Stations (`--n`).
    pub stations: usize,
    /// Their distance from the AP (`--distance`).
    pub distance_m: f64,
    /// Length of the run in seconds (`--stop`).
    pub stop_s: f64,
}

/// What `wifi_assoc.cc` prints, measured here.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StormReport {
    /// Stations that associated (each counted once, at its first association).
    pub associated: usize,
    /// When the last of them first associated, seconds.
    pub last_associated_s: f64,
    /// Association requests sent (first transmissions and retries).
    pub assoc_requests: u64,
    /// Association responses the AP sent.
    pub assoc_responses: u64,
    /// Association requests the AP received.
    pub requests_received: u64,
}

impl fmt::Display for StormReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "associated {}", self.associated)?;
        writeln!(f, "last_associated_s {}", self.last_associated_s)?;
        writeln!(f, "assoc_requests {}", self.assoc_requests)?;
        writeln!(f, "assoc_responses {}", self.assoc_responses)?;
        writeln!(f, "requests_received {}", self.requests_received)
    }
}

impl AssociationStorm {
    /// Runs the storm with RngRun `run` (seed 1).
    pub fn run(&self, run: u64) -> Result<StormReport, WifiInstallError> {
        let mut sim = Simulation::with_seed(1, run);
        let report = self.build(&mut sim)?;
        sim.run().map_err(|e| WifiInstallError::Phy(e.to_string()))?;
        let out = report.borrow().0.clone();
        Ok(out)
    }

    /// Builds the storm in `sim` (empty, at time zero), stopping at `stop_s`; the report fills
    /// in as it runs.
    pub fn build(&self, sim: &mut Simulation) -> Result<StormCounts, WifiInstallError> {
        let ap = node_at(sim, Vector::new(0.0, 0.0, 0.0))?;
        let stations: Vec<ObjectId> = (0..self.stations)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / self.stations as f64;
                node_at(sim, Vector::new(self.distance_m * a.cos(), self.distance_m * a.sin(), 0.0))
            })
            .collect::<Result<_, _>>()?;
        let standard: WifiPhyStandard = "802.11n-2.4GHz".parse().expect("a standard");
        let mut cell = WifiCell::new(standard);
        cell.loss = Loss::Friis;
        cell.rate_control = RateControl::Constant("DsssRate1Mbps".into());
        let channel = cell.channel(sim)?;
        let ssid = AttrValue::String("storm".into());
        let cfg = |mac: &str| cell.config(mac).mac_attr("Ssid", ssid.clone());
        install_wifi(sim, &stations, channel, &cfg("ns3::StaWifiMac"))?;
        install_wifi(sim, &[ap], channel, &cfg("ns3::ApWifiMac"))?;
        let report: StormCounts =
            Rc::new(RefCell::new((StormReport::default(), std::collections::BTreeSet::new())));
        let r = report.clone();
        let sent = move |_: Time, m: &MonitorInfo| {
            let kind = m.packet.peek_header::<WifiMacHeader>().map(|h| h.kind);
            let mut r = r.borrow_mut();
            match kind {
                Ok(FrameKind::AssocRequest) => r.0.assoc_requests += 1,
                Ok(FrameKind::AssocResponse) => r.0.assoc_responses += 1,
                _ => {}
            }
        };
        let r = report.clone();
        let associated = move |path: &str, t: Time, _: &Mac48Address| {
            let node = path.split("/DeviceList").next().unwrap_or(path).to_string();
            let mut r = r.borrow_mut();
            if r.1.insert(node) {
                r.0.associated += 1;
                r.0.last_associated_s = t.as_secs_f64();
            }
        };
        let r = report.clone();
        let received = move |_: Time, m: &MonitorInfo| {
            if m.packet.peek_header::<WifiMacHeader>().is_ok_and(|h| h.kind == FrameKind::AssocRequest) {
                r.borrow_mut().0.requests_received += 1;
            }
        };
        let error = |e: iodsim_core::config::ConfigError| WifiInstallError::Phy(e.to_string());
        let mut config = sim.config();
        config
            .connect_without_context(
                "/NodeList/*/DeviceList/*/$ns3::WifiNetDevice/Phy/MonitorSnifferTx",
                sent,
            )
            .map_err(error)?;
        let ap_rx = "/NodeList/0/DeviceList/0/$ns3::WifiNetDevice/Phy/MonitorSnifferRx";
        config.connect_without_context(ap_rx, received).map_err(error)?;
        config
            .connect("/NodeList/*/DeviceList/*/$ns3::WifiNetDevice/Mac/$ns3::StaWifiMac/Assoc", associated)
            .map_err(error)?;
        sim.stop_at(Time::from_secs_f64(self.stop_s)).expect("in the future");
        Ok(report)
    }
}

/// The storm's report as it fills in, with the stations counted so far.
pub type StormCounts = Rc<RefCell<(StormReport, std::collections::BTreeSet<String>)>>;
