//! The Wi-Fi traces of one simulation are formatted and written on a thread of their own.
//!
//! Why: in a traced Wi-Fi run (every IoD-Sim scenario with `logOnFile`) the radiotap PCAP
//! records and the PHY's ASCII lines were about a fifth of the simulation thread's time, and
//! machines have a second core. The simulation thread now only copies each frame's bytes into a
//! batch; the writer thread turns the batches into the same bytes as before, file by file, in
//! the order the frames were traced, so the files do not change. Nothing of the simulation
//! crosses the thread: a record is the frame's bytes, the time and what the radiotap header or
//! the line needs.
//!
//! Completion is as for the other traces: a file is renamed from `<name>.partial` when it is
//! closed ([`crate::close_traces`]), or when the simulation is dropped, unless a panic is
//! unwinding (then every file stays `.partial`: a run that failed midway leaves no file that
//! looks complete).

use crate::ascii::TextFile;
use crate::capture::{TraceError, TraceFile};
use crate::pcap::Capture;
use iodsim_core::Time;
use iodsim_models::network::ascii::push_seconds_text;
use iodsim_models::network::{Packet, PacketUids};
use iodsim_models::wifi::{fcs_of, psdu_text_into, radiotap_header, RadiotapInfo, WifiMode};
use std::cell::RefCell;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::thread::JoinHandle;

/// Records per batch (about 70 KB of frames in paper_s1). Each hand-over wakes the writer,
/// which costs the simulation thread a few microseconds in the kernel: with 256, paper_s1 gained
/// 1 ms of its 5 ms of trace formatting; with 1024 (20 hand-overs), 2-3 ms.
const BATCH_RECORDS: usize = 1024;
/// Batches in flight before the simulation thread waits for the writer.
const BATCHES_IN_FLIGHT: usize = 8;

/// What the writer makes of one traced frame.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Format {
    /// A PCAP record: the radiotap header, the frame, its FCS.
    Radiotap(RadiotapInfo),
    /// A line of the PHY's ASCII trace: `t` (sent) or `r` (received), and the mode (named on
    /// the writer thread: the name is a table lookup).
    PhyLine { tx: bool, mode: WifiMode },
}

/// A file the writer thread writes.
pub(crate) enum Output {
    Pcap(Capture),
    /// An ASCII trace with the contexts of its sent and received lines.
    Text {
        file: TextFile,
        tx_context: String,
        rx_context: String,
    },
}

struct Record {
    file: u32,
    time: Time,
    format: Format,
    /// The frame is `bytes[previous record's end..end]` of its batch.
    end: usize,
}

struct Batch {
    records: Vec<Record>,
    bytes: Vec<u8>,
}

impl Batch {
    /// Room for a batch of typical frames (96 bytes on average; paper_s1's are 70) from the
    /// start: grown by doubling, a batch is copied several times and touches about twice the
    /// fresh memory.
    fn new() -> Batch {
        Batch { records: Vec::with_capacity(BATCH_RECORDS), bytes: Vec::with_capacity(BATCH_RECORDS * 96) }
    }
}

type CloseReply = SyncSender<Result<Option<PathBuf>, TraceError>>;

enum Message {
    /// The next file (its number is the count of files opened before).
    Open(Output),
    Batch(Batch),
    Close(u32, CloseReply),
    /// Complete every file still open, then stop.
    Finish,
    /// Leave every file still open as `.partial`, then stop.
    Abandon,
}

/// The simulation thread's side: the batch being filled and the channel to the writer.
pub(crate) struct TraceWriter {
    to_writer: SyncSender<Message>,
    /// Batches the writer has emptied, to be filled again (no allocation per batch).
    emptied: Receiver<Batch>,
    batch: Batch,
    /// The final name of each file opened, while it is open.
    open: Vec<Option<PathBuf>>,
    thread: Option<JoinHandle<()>>,
}

/// The writer of a simulation, started by its first Wi-Fi trace (a simulation extension).
#[derive(Default)]
struct WriterSlot(Option<Rc<RefCell<TraceWriter>>>);

/// The simulation's trace writer, started on first use.
pub(crate) fn trace_writer(
    sim: &mut iodsim_core::Simulation,
) -> Result<Rc<RefCell<TraceWriter>>, TraceError> {
    let slot = sim.extension_mut::<WriterSlot>();
    if let Some(w) = &slot.0 {
        return Ok(w.clone());
    }
    let writer = Rc::new(RefCell::new(TraceWriter::start()?));
    slot.0 = Some(writer.clone());
    Ok(writer)
}

impl TraceWriter {
    fn start() -> Result<TraceWriter, TraceError> {
        let (to_writer, from_sim) = mpsc::sync_channel(BATCHES_IN_FLIGHT);
        let (to_sim, emptied) = mpsc::sync_channel(BATCHES_IN_FLIGHT + 1);
        let thread = std::thread::Builder::new()
            .name("iodsim-traces".into())
            .spawn(move || serve(from_sim, to_sim))
            .map_err(|source| TraceError::Io {
                path: PathBuf::from("(trace writer thread)"),
                action: "start the thread",
                source,
            })?;
        Ok(TraceWriter { to_writer, emptied, batch: Batch::new(), open: Vec::new(), thread: Some(thread) })
    }

    /// Hands `output` (final name `path`) to the writer; returns its number for
    /// [`TraceWriter::record`].
    pub fn open(&mut self, path: PathBuf, output: Output) -> u32 {
        let file = self.open.len() as u32;
        self.open.push(Some(path));
        // A writer that has stopped (it panicked) reports it when the file is closed.
        let _ = self.to_writer.send(Message::Open(output));
        file
    }

    /// Queues `packet` for `file` (nothing once the file is closed).
    pub fn record(&mut self, file: u32, time: Time, format: Format, packet: &Packet) {
        if self.open[file as usize].is_none() {
            return;
        }
        packet.copy_to(&mut self.batch.bytes);
        let end = self.batch.bytes.len();
        self.batch.records.push(Record { file, time, format, end });
        if self.batch.records.len() >= BATCH_RECORDS {
            self.send_batch();
        }
    }

    fn send_batch(&mut self) {
        if self.batch.records.is_empty() {
            return;
        }
        let next = self.emptied.try_recv().unwrap_or_else(|_| Batch::new());
        let full = std::mem::replace(&mut self.batch, next);
        let _ = self.to_writer.send(Message::Batch(full));
    }

    /// Asks the writer to complete `file` once everything queued for it is written; the answer
    /// comes on the returned channel. `None` if the file was closed before.
    fn begin_close(&mut self, file: u32) -> Option<PendingClose> {
        let path = self.open[file as usize].take()?;
        self.send_batch();
        let (reply, answer) = mpsc::sync_channel(1);
        // A writer that has stopped is reported by the wait.
        let _ = self.to_writer.send(Message::Close(file, reply));
        Some(PendingClose { path, answer })
    }
}

/// A close asked of the writer thread, not yet answered.
struct PendingClose {
    path: PathBuf,
    answer: Receiver<Result<Option<PathBuf>, TraceError>>,
}

impl PendingClose {
    fn wait(self) -> Result<Option<PathBuf>, TraceError> {
        self.answer.recv().unwrap_or_else(|_| {
            Err(TraceError::Io {
                path: self.path,
                action: "complete the file",
                source: std::io::Error::other("the trace writer thread stopped"),
            })
        })
    }
}

impl Drop for TraceWriter {
    fn drop(&mut self) {
        let last = if std::thread::panicking() {
            Message::Abandon
        } else {
            self.send_batch();
            Message::Finish
        };
        let _ = self.to_writer.send(last);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// One Wi-Fi trace file as the simulation's list of open traces sees it.
pub(crate) struct WriterFile {
    writer: Rc<RefCell<TraceWriter>>,
    file: u32,
    closing: Option<PendingClose>,
}

impl WriterFile {
    pub fn new(writer: Rc<RefCell<TraceWriter>>, file: u32) -> WriterFile {
        WriterFile { writer, file, closing: None }
    }
}

impl TraceFile for WriterFile {
    fn begin_close(&mut self) {
        // Sinks never hold the borrow across an event (see `close_traces`).
        match self.writer.try_borrow_mut() {
            Ok(mut w) => {
                if let Some(pending) = w.begin_close(self.file) {
                    self.closing = Some(pending);
                }
            }
            Err(_) => {
                tracing::warn!(target: "iodsim::helpers", "close_traces called from inside a trace sink")
            }
        }
    }
    fn close(&mut self) -> Result<Option<PathBuf>, TraceError> {
        if self.closing.is_none() {
            self.begin_close();
        }
        self.closing.take().map_or(Ok(None), PendingClose::wait)
    }
}

/// The writer thread: formats and writes the records in order until told to stop (or until
/// the simulation's side is gone without a word, which only a panic does: then abandon).
fn serve(messages: Receiver<Message>, emptied: SyncSender<Batch>) {
    let mut files: Vec<Option<Output>> = Vec::new();
    let mut scratch = Scratch::default();
    for message in messages.iter() {
        match message {
            Message::Open(output) => files.push(Some(output)),
            Message::Batch(mut batch) => {
                let mut start = 0;
                for r in &batch.records {
                    let bytes = &batch.bytes[start..r.end];
                    start = r.end;
                    if let Some(Some(out)) = files.get_mut(r.file as usize) {
                        out.write(r.time, r.format, bytes, &mut scratch);
                    }
                }
                batch.records.clear();
                batch.bytes.clear();
                let _ = emptied.try_send(batch);
            }
            Message::Close(file, reply) => {
                let result =
                    files.get_mut(file as usize).and_then(Option::take).map_or(Ok(None), Output::close);
                let _ = reply.send(result);
            }
            Message::Finish => {
                for out in files.iter_mut().filter_map(Option::take) {
                    if let Err(e) = out.close() {
                        tracing::warn!(target: "iodsim::helpers", "{e}");
                    }
                }
                return;
            }
            Message::Abandon => break,
        }
    }
    files.into_iter().flatten().for_each(Output::abandon);
}

/// The writer thread's reusable buffers, and the text of the last PSDU printed: a frame is
/// traced once when sent and once per receiver, consecutively, so most ASCII lines reuse the
/// text of the line before (compared byte for byte: the text depends on the bytes only).
#[derive(Default)]
struct Scratch {
    frame: Vec<u8>,
    line: String,
    psdu: Vec<u8>,
    psdu_text: String,
    uids: PacketUids,
}

impl Scratch {
    fn psdu_text(&mut self, bytes: &[u8]) -> &str {
        if self.psdu.is_empty() || self.psdu != bytes {
            self.psdu.clear();
            self.psdu.extend_from_slice(bytes);
            self.psdu_text.clear();
            psdu_text_into(&mut self.psdu_text, &Packet::from_bytes(&mut self.uids, bytes));
        }
        &self.psdu_text
    }
}

impl Output {
    fn write(&mut self, time: Time, format: Format, bytes: &[u8], scratch: &mut Scratch) {
        match (self, format) {
            (Output::Pcap(capture), Format::Radiotap(info)) => {
                let frame = &mut scratch.frame;
                frame.clear();
                frame.extend_from_slice(&radiotap_header(&info));
                let at = frame.len();
                frame.extend_from_slice(bytes);
                // The FCS field (written as zero in the simulation) gets its value.
                let fcs_at = frame.len().saturating_sub(4).max(at);
                let fcs = fcs_of(&frame[at..fcs_at]);
                frame.truncate(fcs_at);
                frame.extend_from_slice(&fcs.to_le_bytes());
                capture.write(|w| w.write_bytes(time, frame));
            }
            (Output::Text { file, tx_context, rx_context }, Format::PhyLine { tx, mode }) => {
                let mut line = std::mem::take(&mut scratch.line);
                line.clear();
                line.push_str(if tx { "t " } else { "r " });
                push_seconds_text(&mut line, time);
                let mode = mode.name();
                let (first, second) =
                    if tx { (tx_context.as_str(), mode) } else { (mode, rx_context.as_str()) };
                for part in [" ", first, " ", second, " "] {
                    line.push_str(part);
                }
                line.push_str(scratch.psdu_text(bytes));
                file.line(&line);
                scratch.line = line;
            }
            // Each file is opened with the format its sinks record.
            _ => {}
        }
    }

    fn close(self) -> Result<Option<PathBuf>, TraceError> {
        match self {
            Output::Pcap(mut capture) => capture.close(),
            Output::Text { mut file, .. } => file.close(),
        }
    }

    fn abandon(self) {
        match self {
            Output::Pcap(mut capture) => capture.abandon(),
            Output::Text { mut file, .. } => file.abandon(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ascii::TextFile;
    use iodsim_tests::ScratchDir;

    #[test]
    fn the_psdu_text_is_redone_when_the_bytes_change() {
        let mut uids = PacketUids::default();
        let mut scratch = Scratch::default();
        let mut text = |bytes: &[u8]| {
            let mut s = String::new();
            psdu_text_into(&mut s, &Packet::from_bytes(&mut uids, bytes));
            s
        };
        let (a, b) = (text(&[1, 2, 3]), text(&[1, 2, 4]));
        assert_eq!(scratch.psdu_text(&[1, 2, 3]), a);
        assert_eq!(scratch.psdu_text(&[1, 2, 3]), a);
        // Same length, other bytes: a miss, even though the text may well be the same.
        assert_eq!(scratch.psdu_text(&[1, 2, 4]), b);
        assert_eq!(scratch.psdu, [1, 2, 4]);
    }

    fn line_format() -> Format {
        Format::PhyLine { tx: true, mode: "OfdmRate6Mbps".parse().unwrap() }
    }

    /// Lines queued before a close are all written, in order, and the file is renamed; lines
    /// for a closed file are dropped. Closes asked of two files together are both answered.
    #[test]
    fn closing_writes_what_was_queued_then_renames() {
        let dir = ScratchDir::new("writer-close");
        let paths = [dir.join("a.log"), dir.join("b.log")];
        let w = Rc::new(RefCell::new(TraceWriter::start().unwrap()));
        let mut files: Vec<WriterFile> = paths
            .iter()
            .map(|path| {
                let output = Output::Text {
                    file: TextFile::create(path.clone()).unwrap(),
                    tx_context: "ctx/Tx".into(),
                    rx_context: "ctx/RxOk".into(),
                };
                WriterFile::new(w.clone(), w.borrow_mut().open(path.clone(), output))
            })
            .collect();
        let mut uids = PacketUids::default();
        // More than a batch, so that some cross the thread before the close.
        for i in 0..(BATCH_RECORDS as i64 + 10) {
            for f in &files {
                w.borrow_mut().record(
                    f.file,
                    Time::from_millis(i),
                    line_format(),
                    &Packet::from_bytes(&mut uids, &[7]),
                );
            }
        }
        files.iter_mut().for_each(TraceFile::begin_close);
        for (f, path) in files.iter_mut().zip(&paths) {
            assert_eq!(f.close().unwrap(), Some(path.clone()));
            assert_eq!(f.close().unwrap(), None, "closing twice");
        }
        w.borrow_mut().record(
            files[0].file,
            Time::from_secs(9),
            line_format(),
            &Packet::from_bytes(&mut uids, &[7]),
        );
        drop((files, w));
        for path in &paths {
            let text = std::fs::read_to_string(path).unwrap();
            let lines: Vec<&str> = text.lines().collect();
            assert_eq!(lines.len(), BATCH_RECORDS + 10);
            assert!(lines[0].starts_with("t 0 ctx/Tx OfdmRate6Mbps Payload (size=1)"), "{}", lines[0]);
            assert!(lines[1].starts_with("t 0.001 ctx/Tx"), "{}", lines[1]);
        }
    }

    /// A simulation thread that panics leaves every file still open as `.partial`; one that
    /// ends without closing completes them.
    #[test]
    fn a_panic_leaves_partial_files_and_a_plain_drop_completes_them() {
        let dir = ScratchDir::new("writer-panic");
        for panics in [true, false] {
            let path = dir.join(format!("{panics}.log"));
            let file_path = path.clone();
            let outcome = std::thread::spawn(move || {
                let mut w = TraceWriter::start().unwrap();
                let file = w.open(
                    file_path.clone(),
                    Output::Text {
                        file: TextFile::create(file_path).unwrap(),
                        tx_context: "c".into(),
                        rx_context: "c".into(),
                    },
                );
                let mut uids = PacketUids::default();
                w.record(file, Time::ZERO, line_format(), &Packet::from_bytes(&mut uids, &[1]));
                if panics {
                    panic!("the run fails midway");
                }
            })
            .join();
            assert_eq!(outcome.is_err(), panics);
            let partial = dir.join(format!("{panics}.log.partial"));
            assert_eq!((path.exists(), partial.exists()), (!panics, panics), "panics: {panics}");
        }
    }
}
