//! What the PCAP and ASCII helpers share: the error type, the description of a traced device,
//! and the per-simulation list of open trace files that [`close_traces`] (or the simulation's
//! destroy events) completes.

use iodsim_core::{ConfigError, ObjectError, ObjectId, Simulation};
use iodsim_models::link::NetDevice;
use iodsim_models::network::{Mac48Address, PcapError};
use iodsim_models::Node;
use std::cell::RefCell;
use std::fmt;
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// Why a trace file could not be set up or completed.
#[derive(Debug)]
#[non_exhaustive]
pub enum TraceError {
    /// The device type has no capture format or trace wiring here.
    UnsupportedDevice {
        /// The device.
        device: ObjectId,
        /// Its registered type.
        type_name: &'static str,
        /// The device types that are supported.
        supported: &'static [&'static str],
    },
    /// The device is not installed on a node (no `DeviceList` entry, hence no file name).
    NotInstalled {
        /// The device.
        device: ObjectId,
    },
    /// The device or its node cannot be reached.
    Object(ObjectError),
    /// A trace source could not be connected.
    Config(ConfigError),
    /// A PCAP file could not be created, written or completed.
    Pcap(PcapError),
    /// A trace file of that name is already being written in this simulation (the same device
    /// and prefix enabled twice).
    AlreadyOpen {
        /// The file's final name.
        path: PathBuf,
    },
    /// An ASCII trace file could not be created, written or completed.
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What was being done.
        action: &'static str,
        /// The error.
        source: std::io::Error,
    },
}

impl fmt::Display for TraceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TraceError::UnsupportedDevice { device, type_name, supported } => write!(
                f,
                "device {device:?} is a {type_name}, which these traces do not support (supported: {})",
                supported.join(", ")
            ),
            TraceError::NotInstalled { device } => {
                write!(
                    f,
                    "device {device:?} is not installed on a node (use add_device or an install_* helper)"
                )
            }
            TraceError::AlreadyOpen { path } => {
                write!(f, "trace {} is already being written by this simulation", path.display())
            }
            TraceError::Object(e) => write!(f, "{e}"),
            TraceError::Config(e) => write!(f, "{e}"),
            TraceError::Pcap(e) => write!(f, "{e}"),
            TraceError::Io { path, action, source } => {
                write!(f, "trace {}: cannot {action}: {source}", path.display())
            }
        }
    }
}

impl std::error::Error for TraceError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            TraceError::Object(e) => Some(e),
            TraceError::Config(e) => Some(e),
            TraceError::Pcap(e) => Some(e),
            TraceError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl From<ObjectError> for TraceError {
    fn from(e: ObjectError) -> Self {
        TraceError::Object(e)
    }
}
impl From<ConfigError> for TraceError {
    fn from(e: ConfigError) -> Self {
        TraceError::Config(e)
    }
}
impl From<PcapError> for TraceError {
    fn from(e: PcapError) -> Self {
        TraceError::Pcap(e)
    }
}

/// The device types the trace helpers wire up.
pub(crate) const SUPPORTED: &[&str] =
    &["ns3::CsmaNetDevice", "ns3::PointToPointNetDevice", "ns3::WifiNetDevice"];

/// The device kinds the trace helpers know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum DeviceKind {
    Csma,
    PointToPoint,
    Wifi,
}

/// A device as the trace helpers see it.
#[derive(Clone, Debug)]
pub(crate) struct DeviceInfo {
    pub kind: DeviceKind,
    pub node_id: u32,
    pub index: u32,
    pub address: Mac48Address,
    pub type_name: &'static str,
}

impl DeviceInfo {
    /// The ns-3 path of the device with its concrete type:
    /// `/NodeList/<n>/DeviceList/<d>/$ns3::CsmaNetDevice`.
    pub fn base_path(&self) -> String {
        format!("/NodeList/{}/DeviceList/{}/${}", self.node_id, self.index, self.type_name)
    }

    /// `<prefix>-<node id>-<device index>.<extension>`.
    pub fn file_path(&self, prefix: &Path, extension: &str) -> PathBuf {
        let mut name = prefix.as_os_str().to_owned();
        name.push(format!("-{}-{}.{extension}", self.node_id, self.index));
        PathBuf::from(name)
    }
}

/// Describes `device`, or says why it cannot be traced.
pub(crate) fn describe_device(sim: &Simulation, device: ObjectId) -> Result<DeviceInfo, TraceError> {
    let type_name = sim.type_of(device)?.name;
    let kind = match type_name {
        "ns3::CsmaNetDevice" => DeviceKind::Csma,
        "ns3::PointToPointNetDevice" => DeviceKind::PointToPoint,
        "ns3::WifiNetDevice" => DeviceKind::Wifi,
        _ => return Err(TraceError::UnsupportedDevice { device, type_name, supported: SUPPORTED }),
    };
    let core = sim.get_as::<dyn NetDevice>(device)?.core();
    let node = core.node.ok_or(TraceError::NotInstalled { device })?;
    let node_id = sim.get_as::<Node>(node)?.id();
    Ok(DeviceInfo { kind, node_id, index: core.if_index, address: core.address, type_name })
}

/// Every device of every node, in `NodeList` then `DeviceList` order, whose type is one of
/// `types` (loopback devices and others are left out).
pub(crate) fn supported_devices(sim: &Simulation, types: &[&str]) -> Vec<ObjectId> {
    let mut out = Vec::new();
    for &node in sim.root(iodsim_models::node::NODE_LIST) {
        let Ok(n) = sim.get_as::<Node>(node) else { continue };
        for &dev in n.devices() {
            if sim.type_of(dev).is_ok_and(|t| types.contains(&t.name)) {
                out.push(dev);
            }
        }
    }
    out
}

/// A trace file that is completed (flushed and renamed into place) when closed.
pub(crate) trait TraceFile {
    /// Starts completing the file where that happens on another thread, so that closing many
    /// files, or doing other work meanwhile, does not wait for each in turn.
    fn begin_close(&mut self) {}
    /// Completes the file; returns its final name, or `None` if it was already closed.
    fn close(&mut self) -> Result<Option<PathBuf>, TraceError>;
}

/// The trace files a simulation has open (a simulation extension).
#[derive(Default)]
struct OpenTraces {
    files: Vec<(PathBuf, Rc<RefCell<dyn TraceFile>>)>,
    destroy_registered: bool,
}

/// Refuses a second writer of the same file: both would write to one `.partial` file.
pub(crate) fn check_not_open(sim: &mut Simulation, path: &Path) -> Result<(), TraceError> {
    if sim.extension_mut::<OpenTraces>().files.iter().any(|(p, _)| p == path) {
        return Err(TraceError::AlreadyOpen { path: path.to_owned() });
    }
    Ok(())
}

/// Records `file` (final name `path`) as open, so that [`close_traces`] and the simulation's
/// destroy events complete it.
pub(crate) fn register(sim: &mut Simulation, path: PathBuf, file: Rc<RefCell<dyn TraceFile>>) {
    let open = sim.extension_mut::<OpenTraces>();
    open.files.push((path, file));
    if !open.destroy_registered {
        open.destroy_registered = true;
        sim.schedule_destroy(|sim| {
            if let Err(e) = close_traces(sim) {
                tracing::warn!(target: "iodsim::helpers", "{e}");
            }
        });
    }
}

/// Starts completing the trace files written on the simulation's trace writer thread, for
/// [`close_traces`] to finish: the thread completes them while the caller does other work.
/// Packets traced after this are not recorded in those files.
pub fn begin_closing_traces(sim: &mut Simulation) {
    for (_, file) in &sim.extension_mut::<OpenTraces>().files {
        // A sink never holds the borrow across an event, so this succeeds outside a trace sink.
        match file.try_borrow_mut() {
            Ok(mut f) => f.begin_close(),
            Err(_) => {
                tracing::warn!(target: "iodsim::helpers", "close_traces called from inside a trace sink")
            }
        }
    }
}

/// Completes every PCAP and ASCII trace file of the simulation (flush, then rename from
/// `<name>.partial` to `<name>`), in the order they were enabled; returns their final names.
///
/// [`Simulation::destroy`] calls this through a destroy event registered by the first
/// `enable_*` call, logging failures as warnings; call it yourself to see the errors, or to read
/// the files before destroying the simulation. Closing twice is harmless: files already closed
/// are skipped. Every file is attempted; the first failure is returned. Packets traced after
/// closing are not recorded.
pub fn close_traces(sim: &mut Simulation) -> Result<Vec<PathBuf>, TraceError> {
    // The writer thread's files first all asked, then each awaited: one wait, not one per file.
    begin_closing_traces(sim);
    let files = std::mem::take(&mut sim.extension_mut::<OpenTraces>().files);
    let mut closed = Vec::with_capacity(files.len());
    let mut first_error = None;
    for (_, file) in files {
        let Ok(mut f) = file.try_borrow_mut() else { continue };
        match f.close() {
            Ok(Some(path)) => closed.push(path),
            Ok(None) => {}
            Err(e) if first_error.is_none() => first_error = Some(e),
            Err(e) => tracing::warn!(target: "iodsim::helpers", "{e}"),
        }
    }
    match first_error {
        Some(e) => Err(e),
        None => Ok(closed),
    }
}
