//! Running a scenario: results folder, progress, recording, report and CSV files.

mod csv;
mod netrec;
mod progress;
mod record;
mod report;
mod results;
mod routing;
mod xml;

pub use record::{Recorder, Sample, StateChange};
pub use results::{results_folder, write_atomic, AtomicFile};

use crate::scenario::Scenario;
use iodsim_core::Time;
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::Instant;

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Put the results folder under this directory instead of the scenario's `resultsPath`.
    pub results_dir: Option<PathBuf>,
    /// Print progress on stdout.
    pub progress: bool,
    /// Interval of the trajectory and energy samples.
    pub sample_interval: Time,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { results_dir: None, progress: true, sample_interval: Time::from_millis(100) }
    }
}

/// What a finished run reports.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// The results folder.
    pub results: PathBuf,
    /// Events executed.
    pub events: u64,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// Simulated seconds.
    pub simulated_seconds: f64,
}

/// Runs a built scenario and writes its results folder. Files appear only when complete
/// (written under a temporary name, then renamed); `summary.xml` is written last.
///
/// A scenario runs once (a second call is an error, before any file is written): afterwards `s`
/// holds the finished world, to inspect or to drop.
pub fn run(s: &mut Scenario, options: &RunOptions) -> std::io::Result<RunSummary> {
    if s.sim.events_executed() > 0 {
        return Err(std::io::Error::other("this scenario has already run: build it again to run it again"));
    }
    let started = chrono::Local::now();
    let stamp = started.format("%Y-%m-%d.%H-%M-%S").to_string();
    let dir = results_folder(&s.results_path, options.results_dir.as_deref(), &s.name, &stamp)?;
    let progress =
        Rc::new(RefCell::new(progress::Progress::new(options.progress, &ctime(&started), s.duration)));
    let drones: Vec<_> = s.drones.iter().copied().zip(s.energy.iter().copied()).collect();
    let recorder = Recorder::attach(&mut s.sim, drones, options.sample_interval);
    let entities: Vec<_> = s.drones.iter().chain(&s.zsps).chain(&s.remotes).copied().collect();
    let net = netrec::NetRecorder::attach(&mut s.sim, &entities);
    progress::Progress::attach(&progress, &mut s.sim);
    let tables = if s.log_on_file { Some(traces(s, &dir)?) } else { None };
    let wall = Instant::now();
    let _log = LogGuard::install(&s.log_components, if s.log_on_file { Some(dir.as_path()) } else { None })?;
    s.sim.run().map_err(|e| std::io::Error::other(e.to_string()))?;
    recorder.borrow_mut().sample(&s.sim);
    // The trace writer thread completes its files while this one writes the report.
    iodsim_helpers::begin_closing_traces(&mut s.sim);
    let wall_seconds = wall.elapsed().as_secs_f64();
    if let Some(tables) = tables {
        write_atomic(&dir, "ipv4-routing-tables.txt", tables.borrow().as_bytes())?;
    }
    let log = progress.borrow_mut().finish(&ctime(&chrono::Local::now()));
    write_atomic(&dir, "progress.log", &log)?;
    let rec = recorder.borrow();
    let changes = rec.state_changes.borrow();
    let names = entity_names(s);
    let net = net.borrow();
    let (samples, changes, net_data) = (&rec.samples[..], &changes[..], &*net);
    let labels = csv::device_labels(&s.sim, &net);
    std::thread::scope(|scope| {
        // The CSV files need only recorded data: a second thread writes them while this one
        // (the simulation's) writes what needs the simulation's objects.
        let csvs = scope.spawn(|| write_csv_files(&dir, samples, changes, net_data, &names, &labels));
        let xml = if s.log_on_file {
            let facts = report::RunFacts {
                scenario: &s.name,
                executed_at: &stamp,
                real_seconds: wall_seconds as u64,
            };
            // Written into its temporary file as it goes, renamed last.
            let file = AtomicFile::create(&dir, "summary.xml")?;
            let mut w = xml::XmlWriter::into_file(report::SUMMARY_COMMENT, file);
            report::summary_xml(s, &rec, &net, &facts, &mut w);
            Some(w.finish_file()?)
        } else {
            None
        };
        csvs.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
        iodsim_helpers::close_traces(&mut s.sim).map_err(|e| std::io::Error::other(e.to_string()))?;
        // Last: a summary.xml in the folder says every other file is complete.
        if let Some(xml) = xml {
            xml.commit()?;
        }
        Ok::<_, std::io::Error>(())
    })?;
    Ok(RunSummary {
        results: dir,
        events: s.sim.events_executed(),
        wall_seconds,
        simulated_seconds: s.sim.now().as_secs_f64(),
    })
}

/// The CSV files of the recorded samples, state changes and packets.
fn write_csv_files(
    dir: &Path,
    samples: &[Vec<Sample>],
    changes: &[StateChange],
    net: &netrec::NetRecorder,
    names: &[(iodsim_core::ObjectId, String)],
    labels: &csv::DeviceLabels,
) -> std::io::Result<()> {
    write_atomic(dir, "rssi.csv", csv::rssi_csv(net, names, labels).as_bytes())?;
    write_atomic(dir, "trajectory.csv", csv::trajectory_csv(samples).as_bytes())?;
    write_atomic(dir, "energy.csv", csv::energy_csv(samples).as_bytes())?;
    write_atomic(dir, "peripheral_states.csv", csv::peripheral_states_csv(changes).as_bytes())?;
    write_atomic(dir, "transfers.csv", csv::transfers_csv(net, names).as_bytes())?;
    write_atomic(dir, "app_packets.csv", csv::app_packets_csv(net).as_bytes())?;
    Ok(())
}

/// The traces of `logOnFile`, named as the reference names them: per Wi-Fi device a radiotap
/// PCAP (`wifi-phy-<stack>-<group>-host-<node id>-<device index>.pcap`) and the PHY's ASCII trace
/// (`wifi-phy-<stack>-<group>-host-<entity index>-<netDevices index>.log`); the routing tables
/// at t = 1 s (returned, written after the run).
fn traces(s: &mut Scenario, dir: &Path) -> std::io::Result<Rc<RefCell<String>>> {
    let io = |e: iodsim_helpers::TraceError| std::io::Error::other(e.to_string());
    for w in &s.wifi_devices {
        let prefix = dir.join(format!("wifi-phy-{}-{}-host", w.stack, w.group));
        iodsim_helpers::enable_pcap(&mut s.sim, w.device, prefix).map_err(io)?;
        let log = dir.join(format!("wifi-phy-{}-{}-host-{}-{}.log", w.stack, w.group, w.entity, w.index));
        iodsim_helpers::enable_wifi_ascii(&mut s.sim, w.device, log).map_err(io)?;
    }
    // The backbone's devices, promiscuous as the reference captures them.
    for &dev in &s.backbone {
        iodsim_helpers::enable_pcap_promiscuous(&mut s.sim, dev, dir.join("internet")).map_err(io)?;
        iodsim_helpers::enable_ascii(&mut s.sim, dev, dir.join("internet")).map_err(io)?;
    }
    let tables = Rc::new(RefCell::new(String::new()));
    let t = tables.clone();
    let has_networks = !s.wifi_devices.is_empty();
    if has_networks && s.duration >= routing::PRINT_AT {
        s.sim
            .schedule_at(routing::PRINT_AT, move |sim| *t.borrow_mut() = routing::routing_tables(sim))
            .expect("1 s is not in the past before the run");
    }
    Ok(tables)
}

/// `drone<i>`, `zsp<i>`, `remote<i>` for each entity node.
fn entity_names(s: &Scenario) -> Vec<(iodsim_core::ObjectId, String)> {
    let named = |list: &[iodsim_core::ObjectId], prefix: &str| {
        list.iter().enumerate().map(|(i, &n)| (n, format!("{prefix}{i}"))).collect::<Vec<_>>()
    };
    [named(&s.drones, "drone"), named(&s.zsps, "zsp"), named(&s.remotes, "remote")].concat()
}

/// C `ctime()` text without the newline, as ns-3's progress lines use it.
fn ctime(t: &chrono::DateTime<chrono::Local>) -> String {
    t.format("%a %b %e %H:%M:%S %Y").to_string()
}

/// `LEVEL target: message field=value ...`: the line `tracing_subscriber`'s full format writes
/// without time, spans or colour, written without its per-character escaping of control
/// characters (which was most of the cost of a logging run's log; our messages have none).
struct PlainLine;

impl<S, N> tracing_subscriber::fmt::FormatEvent<S, N> for PlainLine
where
    S: tracing::Subscriber + for<'a> tracing_subscriber::registry::LookupSpan<'a>,
    N: for<'a> tracing_subscriber::fmt::FormatFields<'a> + 'static,
{
    fn format_event(
        &self,
        _: &tracing_subscriber::fmt::FmtContext<'_, S, N>,
        mut w: tracing_subscriber::fmt::format::Writer<'_>,
        event: &tracing::Event<'_>,
    ) -> std::fmt::Result {
        let meta = event.metadata();
        write!(w, "{:>5} {}: ", meta.level(), meta.target())?;
        let mut fields = PlainFields { w: &mut w, first: true, result: Ok(()) };
        event.record(&mut fields);
        fields.result?;
        w.write_char('\n')
    }
}

/// The message as text, then the other fields as ` name=value` (values by `Debug`).
struct PlainFields<'w, 'a> {
    w: &'w mut tracing_subscriber::fmt::format::Writer<'a>,
    first: bool,
    result: std::fmt::Result,
}

impl tracing::field::Visit for PlainFields<'_, '_> {
    fn record_debug(&mut self, field: &tracing::field::Field, value: &dyn std::fmt::Debug) {
        let sep = if self.first { "" } else { " " };
        self.first = false;
        if self.result.is_ok() {
            self.result = if field.name() == "message" {
                write!(self.w, "{sep}{value:?}")
            } else {
                write!(self.w, "{sep}{}={value:?}", field.name())
            };
        }
    }
}

/// Routes the scenario's log components to `scenario.log` (when `logOnFile`) or stderr for the
/// duration of the run, on this thread only.
struct LogGuard {
    _guard: Option<tracing::subscriber::DefaultGuard>,
}

impl LogGuard {
    fn install(components: &[String], dir: Option<&Path>) -> std::io::Result<LogGuard> {
        let filter =
            iodsim_core::log::filter(components).map_err(|e| std::io::Error::other(format!("{e:?}")))?;
        let builder = tracing_subscriber::fmt()
            .with_env_filter(filter)
            .with_ansi(false)
            .without_time()
            .event_format(PlainLine);
        let guard = match dir {
            Some(dir) => {
                // Buffered: a write call per line was a tenth of a logging run. The buffer is
                // flushed when the guard drops the subscriber at the end of the run.
                let file = std::io::BufWriter::with_capacity(
                    1 << 16,
                    std::fs::File::create(dir.join("scenario.log"))?,
                );
                tracing::subscriber::set_default(builder.with_writer(std::sync::Mutex::new(file)).finish())
            }
            None => tracing::subscriber::set_default(builder.with_writer(std::io::stderr).finish()),
        };
        Ok(LogGuard { _guard: Some(guard) })
    }
}

#[cfg(test)]
mod tests {
    use super::PlainLine;
    use std::sync::{Arc, Mutex};

    #[derive(Clone, Default)]
    struct Buffer(Arc<Mutex<Vec<u8>>>);

    impl std::io::Write for Buffer {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// The lines of a few events, with `tracing_subscriber`'s full format or ours.
    fn lines(plain: bool) -> String {
        let buffer = Buffer::default();
        let out = buffer.clone();
        let builder = tracing_subscriber::fmt()
            .with_max_level(tracing::Level::TRACE)
            .with_ansi(false)
            .without_time()
            .with_writer(move || out.clone());
        let log = || {
            tracing::debug!(target: "iodsim::energy", "Plevel for Drone #{}: {} W", 0, 30.05);
            tracing::info!(target: "iodsim::x", count = 3, name = "a b", "with fields");
            tracing::warn!(target: "iodsim::y", "a \"quoted\" word");
        };
        if plain {
            tracing::subscriber::with_default(builder.event_format(PlainLine).finish(), log);
        } else {
            tracing::subscriber::with_default(builder.finish(), log);
        }
        let text = String::from_utf8(buffer.0.lock().unwrap().clone()).unwrap();
        text
    }

    #[test]
    fn plain_lines_are_the_full_format_without_time() {
        let ours = lines(true);
        assert_eq!(ours, lines(false));
        assert!(ours.starts_with("DEBUG iodsim::energy: Plevel for Drone #0: 30.05 W\n"), "{ours}");
    }
}
