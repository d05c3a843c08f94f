//! PCAP capture files per device, written with the `pcap-file` crate, named as ns-3 names them
//! (`<prefix>-<node id>-<device id>.pcap`), timestamps in simulated time.
//!
//! A capture is written to `<name>.partial` and renamed to `<name>` when it is closed
//! ([`PcapWriter::close`], or drop outside a panic), so a run that is killed or panics never
//! leaves a file that looks complete.
//!
//! Timestamps use the nanosecond PCAP format (magic `0xa1b23c4d`) by default, which Wireshark and
//! tshark read; [`PcapOptions::nanoseconds`] `false` writes the classic microsecond format that
//! ns-3 writes by default.

use super::packet::Packet;
use iodsim_core::Time;
use pcap_file::pcap::{PcapHeader, PcapPacket};
use pcap_file::{DataLink, Endianness, TsResolution};
use std::fmt;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The link-layer header type of a capture (libpcap `LINKTYPE_*`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkType {
    /// Ethernet II / 802.3 (1): CSMA devices.
    Ethernet,
    /// PPP (9): point-to-point devices (2-byte protocol field, no HDLC framing).
    Ppp,
    /// IEEE 802.11 with a radiotap header (127): Wi-Fi devices.
    Ieee80211Radiotap,
}

impl LinkType {
    /// The libpcap number.
    pub fn number(self) -> u32 {
        match self {
            LinkType::Ethernet => 1,
            LinkType::Ppp => 9,
            LinkType::Ieee80211Radiotap => 127,
        }
    }
    fn data_link(self) -> DataLink {
        match self {
            LinkType::Ethernet => DataLink::ETHERNET,
            LinkType::Ppp => DataLink::PPP,
            LinkType::Ieee80211Radiotap => DataLink::IEEE802_11_RADIOTAP,
        }
    }
}

/// Capture settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PcapOptions {
    /// Bytes kept of each packet (ns-3's default 65535); longer packets are truncated in the file
    /// and keep their original length.
    pub snaplen: u32,
    /// Nanosecond timestamps (default) or microseconds.
    pub nanoseconds: bool,
}

impl Default for PcapOptions {
    fn default() -> Self {
        PcapOptions { snaplen: 65535, nanoseconds: true }
    }
}

/// A capture file that cannot be written.
#[derive(Debug)]
#[non_exhaustive]
pub enum PcapError {
    /// The file system refused (create, write, flush or rename).
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What was being done.
        action: &'static str,
        /// The error.
        source: std::io::Error,
    },
    /// The PCAP encoder refused a record.
    Format {
        /// The file concerned.
        path: PathBuf,
        /// Its reason.
        reason: String,
    },
    /// A timestamp before time zero cannot be stored.
    NegativeTime {
        /// The file concerned.
        path: PathBuf,
        /// The time given.
        time: Time,
    },
}

impl fmt::Display for PcapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PcapError::Io { path, action, source } => {
                write!(f, "pcap {}: cannot {action}: {source}", path.display())
            }
            PcapError::Format { path, reason } => write!(f, "pcap {}: {reason}", path.display()),
            PcapError::NegativeTime { path, time } => {
                write!(f, "pcap {}: cannot store the negative time {time}", path.display())
            }
        }
    }
}

impl std::error::Error for PcapError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PcapError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// The ns-3 file name of a device's capture: `<prefix>-<node id>-<device id>.pcap`.
pub fn pcap_file_name(prefix: &str, node: u32, device: u32) -> String {
    format!("{prefix}-{node}-{device}.pcap")
}

/// Writes one capture file. See the module documentation for naming and completion.
pub struct PcapWriter {
    path: PathBuf,
    partial: PathBuf,
    inner: Option<pcap_file::pcap::PcapWriter<BufWriter<File>>>,
    snaplen: u32,
    link: LinkType,
    scratch: Vec<u8>,
    packets: u64,
}

impl fmt::Debug for PcapWriter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("PcapWriter")
            .field("path", &self.path)
            .field("link", &self.link)
            .field("packets", &self.packets)
            .finish()
    }
}

impl PcapWriter {
    /// Starts a capture that will be `path` once closed, with default options.
    pub fn create(path: impl Into<PathBuf>, link: LinkType) -> Result<PcapWriter, PcapError> {
        PcapWriter::create_with(path, link, PcapOptions::default())
    }

    /// Starts a capture with the given options.
    pub fn create_with(
        path: impl Into<PathBuf>,
        link: LinkType,
        options: PcapOptions,
    ) -> Result<PcapWriter, PcapError> {
        let path = path.into();
        let mut partial = path.clone().into_os_string();
        partial.push(".partial");
        let partial = PathBuf::from(partial);
        let file = File::create(&partial).map_err(|source| PcapError::Io {
            path: partial.clone(),
            action: "create the file",
            source,
        })?;
        let header = PcapHeader {
            version_major: 2,
            version_minor: 4,
            ts_correction: 0,
            ts_accuracy: 0,
            snaplen: options.snaplen,
            datalink: link.data_link(),
            ts_resolution: if options.nanoseconds {
                TsResolution::NanoSecond
            } else {
                TsResolution::MicroSecond
            },
            endianness: Endianness::Little,
        };
        // 64 KiB: a write call per 8 KiB (the default) was a measurable share of a traced run.
        let inner = pcap_file::pcap::PcapWriter::with_header(BufWriter::with_capacity(1 << 16, file), header)
            .map_err(|e| convert(&partial, "write the file header", e))?;
        Ok(PcapWriter {
            path,
            partial,
            inner: Some(inner),
            snaplen: options.snaplen,
            link,
            scratch: Vec::new(),
            packets: 0,
        })
    }

    /// The name the file gets when closed.
    pub fn path(&self) -> &Path {
        &self.path
    }
    /// The link type.
    pub fn link_type(&self) -> LinkType {
        self.link
    }
    /// Records written so far.
    pub fn packets(&self) -> u64 {
        self.packets
    }

    /// Records `packet` (its bytes, virtual zeros materialised into a reused buffer) at `time`.
    pub fn write_packet(&mut self, time: Time, packet: &Packet) -> Result<(), PcapError> {
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.clear();
        packet.copy_to(&mut scratch);
        let r = self.write_bytes(time, &scratch);
        self.scratch = scratch;
        r
    }

    /// Records raw frame bytes at `time`.
    pub fn write_bytes(&mut self, time: Time, bytes: &[u8]) -> Result<(), PcapError> {
        if time.is_negative() {
            return Err(PcapError::NegativeTime { path: self.partial.clone(), time });
        }
        let Some(inner) = self.inner.as_mut() else {
            unreachable!("the writer is only emptied by close and drop")
        };
        let kept = &bytes[..bytes.len().min(self.snaplen as usize)];
        let orig_len = u32::try_from(bytes.len()).unwrap_or(u32::MAX);
        let record = PcapPacket::new(Duration::from_nanos(time.as_nanos() as u64), orig_len, kept);
        inner.write_packet(&record).map_err(|e| convert(&self.partial, "write a packet", e))?;
        self.packets += 1;
        Ok(())
    }

    /// Stops writing and leaves the `.partial` file as it is, not completed: what a run that
    /// failed midway leaves.
    pub fn abandon(mut self) {
        self.inner.take();
    }

    /// Flushes the file and gives it its final name; returns that name.
    pub fn close(mut self) -> Result<PathBuf, PcapError> {
        self.finish()?;
        Ok(self.path.clone())
    }

    fn finish(&mut self) -> Result<(), PcapError> {
        let Some(inner) = self.inner.take() else { return Ok(()) };
        let io = |action, source| PcapError::Io { path: self.partial.clone(), action, source };
        let mut w = inner.into_writer();
        w.flush().map_err(|e| io("flush the file", e))?;
        let file = w.into_inner().map_err(|e| io("flush the file", e.into_error()))?;
        // Renamed, not synced: whole or absent after an interruption, like every results file.
        drop(file);
        std::fs::rename(&self.partial, &self.path).map_err(|e| io("rename the file to its final name", e))
    }
}

impl Drop for PcapWriter {
    /// Completes the file unless the thread is panicking (then the `.partial` file stays).
    fn drop(&mut self) {
        if self.inner.is_some() && !std::thread::panicking() {
            if let Err(e) = self.finish() {
                tracing::warn!(target: "iodsim::network", "{e}");
            }
        }
    }
}

fn convert(path: &Path, action: &'static str, e: pcap_file::PcapError) -> PcapError {
    match e {
        pcap_file::PcapError::IoError(source) => PcapError::Io { path: path.to_owned(), action, source },
        other => PcapError::Format { path: path.to_owned(), reason: other.to_string() },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::packet::PacketUids;

    pub(crate) fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("iodsim-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn file_is_renamed_on_close_and_reads_back() {
        let dir = temp_dir("pcap-close");
        let path = dir.join(pcap_file_name("csma", 3, 1));
        assert!(path.ends_with("csma-3-1.pcap"));
        let mut w = PcapWriter::create(&path, LinkType::Ethernet).unwrap();
        let mut uids = PacketUids::default();
        w.write_packet(Time::from_nanos(1_500_000_123), &Packet::zeros(&mut uids, 60)).unwrap();
        w.write_bytes(Time::from_secs(2), &[1, 2, 3]).unwrap();
        assert!(!path.exists(), "an open capture has its .partial name");
        assert!(dir.join("csma-3-1.pcap.partial").exists());
        let e = w.write_bytes(Time::from_nanos(-1), &[]).unwrap_err();
        assert!(e.to_string().contains("negative time"), "{e}");
        assert_eq!(w.close().unwrap(), path);
        assert!(!dir.join("csma-3-1.pcap.partial").exists());

        let mut r = pcap_file::pcap::PcapReader::new(File::open(&path).unwrap()).unwrap();
        assert_eq!(r.header().datalink, DataLink::ETHERNET);
        assert_eq!(r.header().ts_resolution, TsResolution::NanoSecond);
        let p = r.next_packet().unwrap().unwrap();
        assert_eq!(p.timestamp, Duration::from_nanos(1_500_000_123));
        assert_eq!(p.data.len(), 60);
        let p = r.next_packet().unwrap().unwrap();
        assert_eq!(&p.data[..], &[1, 2, 3]);
        assert!(r.next_packet().is_none());
        std::fs::remove_dir_all(dir).ok();
    }

    #[test]
    fn a_panicking_run_leaves_only_the_partial_file() {
        let dir = temp_dir("pcap-panic");
        let path = dir.join("p2p-0-0.pcap");
        let p2 = path.clone();
        let r = std::thread::spawn(move || {
            let mut w = PcapWriter::create(&p2, LinkType::Ppp).unwrap();
            w.write_bytes(Time::ZERO, &[0, 0x21]).unwrap();
            panic!("interrupted run");
        })
        .join();
        assert!(r.is_err());
        assert!(!path.exists());
        assert!(dir.join("p2p-0-0.pcap.partial").exists());
        // Dropping normally completes the file, with microsecond timestamps if asked.
        let opts = PcapOptions { nanoseconds: false, snaplen: 4 };
        let mut w = PcapWriter::create_with(&path, LinkType::Ppp, opts).unwrap();
        w.write_bytes(Time::from_micros(7), &[0, 0x21, 0x45, 0, 0, 0]).unwrap();
        drop(w);
        // (pcap-file's reader refuses orig_len > snaplen, which libpcap accepts: read raw.)
        let bytes = std::fs::read(&path).unwrap();
        let le = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
        assert_eq!((le(0), le(16), le(20)), (0xa1b2_c3d4, 4, 9), "magic, snaplen, link type");
        assert_eq!((le(24), le(28), le(32), le(36)), (0, 7, 4, 6), "s, us, kept, original length");
        assert_eq!(bytes.len(), 24 + 16 + 4);
        std::fs::remove_dir_all(dir).ok();
    }
}
