//! UE measurement reporting (3GPP TS 36.331 §5.5, as ns-3's `LteUeRrc` does it): the
//! reporting configurations an eNB gives its UEs (events A1 to A5 on RSRP or RSRQ, with
//! thresholds, hysteresis, time-to-trigger and a report interval), the layer-3 filtering of the
//! PHY's measurements, the evaluation of the entering and leaving conditions at each
//! measurement, and the measurement reports they trigger.
//!
//! [`UeMeasurements`] is a machine without I/O: it asks for timers (time-to-trigger, the next
//! periodic report) through [`UeMeasurements::take_timers`] and is told when they fire; a timer
//! that was cancelled meanwhile finds nothing and does nothing. The RRC schedules them and
//! carries the reports to the eNB.
//!
//! ```
//! use iodsim_core::Time;
//! use iodsim_models::lte::measurement::{Event, Quantity, ReportConfig, UeMeasurements};
//! // ns-3's ANR configuration: event A4 on RSRQ above range 0 (any neighbour).
//! let a4 = ReportConfig { event: Event::A4, threshold1: 0, quantity: Quantity::Rsrq, ..ReportConfig::default() };
//! let mut m = UeMeasurements::default();
//! m.configure(4, 4, vec![(1, a4)]);
//! m.save(1, -84.0, -4.0, true); // the serving cell
//! m.save(2, -91.0, -11.5, true); // a neighbour
//! assert!(m.evaluate(1, 1).is_empty());
//! let timers = m.take_timers(); // the first report, 1 µs later
//! assert_eq!(timers.len(), 1);
//! let report = m.fire(timers[0].kind, 1, timers[0].seq, 1).pop().unwrap();
//! assert_eq!((report.pcell_rsrp, report.pcell_rsrq), (57, 32));
//! assert_eq!(report.neighbours[0].cell, 2);
//! assert_eq!(m.take_timers()[0].delay, Time::from_millis(480)); // then every 480 ms
//! ```

use iodsim_core::Time;
use std::collections::{BTreeMap, BTreeSet, VecDeque};

/// The measurement events of TS 36.331 §5.5.4.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// The serving cell becomes better than a threshold.
    A1,
    /// The serving cell becomes worse than a threshold.
    A2,
    /// A neighbour becomes an offset better than the serving cell.
    A3,
    /// A neighbour becomes better than a threshold.
    A4,
    /// The serving cell worse than threshold 1 and a neighbour better than threshold 2.
    A5,
}

/// What an event compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Reference signal received power (thresholds as RSRP ranges, TS 36.133 §9.1.4).
    Rsrp,
    /// Reference signal received quality (thresholds as RSRQ ranges, §9.1.7).
    Rsrq,
}

/// One reporting configuration (`ReportConfigEutra`, ns-3's defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReportConfig {
    /// The event.
    pub event: Event,
    /// Threshold (range) of A1, A2, A4, and A5's serving-cell threshold.
    pub threshold1: u8,
    /// A5's neighbour threshold (range).
    pub threshold2: u8,
    /// What the event compares, and the neighbours are sorted by.
    pub quantity: Quantity,
    /// Hysteresis, IE value (0 to 30: half decibels).
    pub hysteresis: u8,
    /// Time to trigger.
    pub time_to_trigger: Time,
    /// A3's offset, IE value (−30 to 30: half decibels).
    pub a3_offset: i8,
    /// A3: report when a cell leaves the triggered list too.
    pub report_on_leave: bool,
    /// Neighbours a report lists at most.
    pub max_report_cells: u8,
    /// Between reports while the event holds.
    pub report_interval: Time,
}

impl Default for ReportConfig {
    fn default() -> Self {
        ReportConfig {
            event: Event::A1,
            threshold1: 0,
            threshold2: 0,
            quantity: Quantity::Rsrp,
            hysteresis: 0,
            time_to_trigger: Time::ZERO,
            a3_offset: 0,
            report_on_leave: false,
            max_report_cells: 8,
            report_interval: Time::from_millis(480),
        }
    }
}

/// RSRP (dBm) as its report range (TS 36.133 §9.1.4: 0 to 97).
pub fn rsrp_range(dbm: f64) -> u8 {
    (dbm + 141.0).floor().clamp(0.0, 97.0) as u8
}

/// The RSRP (dBm) at the bottom of `range`.
pub fn rsrp_dbm(range: u8) -> f64 {
    f64::from(range) - 141.0
}

/// RSRQ (dB) as its report range (TS 36.133 §9.1.7: 0 to 34).
pub fn rsrq_range(db: f64) -> u8 {
    (db * 2.0 + 40.0).floor().clamp(0.0, 34.0) as u8
}

/// The RSRQ (dB) at the bottom of `range`.
pub fn rsrq_db(range: u8) -> f64 {
    (f64::from(range) - 40.0) * 0.5
}

/// One cell in a measurement report.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CellResult {
    /// Its cell identity.
    pub cell: u16,
    /// RSRP range.
    pub rsrp: u8,
    /// RSRQ range.
    pub rsrq: u8,
}

/// A measurement report (`MeasurementReport`): the serving cell's ranges and the triggered
/// neighbours, best first by the event's quantity.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MeasurementReport {
    /// The measurement identity.
    pub meas_id: u8,
    /// The serving cell's RSRP range.
    pub pcell_rsrp: u8,
    /// The serving cell's RSRQ range.
    pub pcell_rsrq: u8,
    /// The neighbours.
    pub neighbours: Vec<CellResult>,
}

/// Which timer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimerKind {
    /// A time-to-trigger for entering cells.
    Enter,
    /// A time-to-trigger for leaving cells.
    Leave,
    /// The next report.
    Report,
}

/// A timer the machine asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Timer {
    /// From now.
    pub delay: Time,
    /// Which.
    pub kind: TimerKind,
    /// For which measurement identity.
    pub meas_id: u8,
    /// Its number (a fired timer whose number is no longer pending does nothing).
    pub seq: u64,
}

/// ns-3's `UE_MEASUREMENT_REPORT_DELAY`: the first report of a triggered event.
const FIRST_REPORT_DELAY: Time = Time::from_micros(1);

#[derive(Clone, Debug)]
struct Pending {
    seq: u64,
    cells: Vec<u16>,
}

#[derive(Clone, Debug, Default)]
struct Triggered {
    cells: BTreeSet<u16>,
    reports_sent: u32,
    /// The periodic report timer, if running.
    report_seq: Option<u64>,
}

/// The stored (filtered) measurements of one cell.
#[derive(Clone, Copy, Debug)]
struct Stored {
    rsrp: f64,
    rsrq: f64,
}

/// A UE's measurement state (ns-3's `VarMeasConfig`, `VarMeasReportList`, stored values and
/// time-to-trigger queues).
#[derive(Clone, Debug)]
pub struct UeMeasurements {
    a_rsrp: f64,
    a_rsrq: f64,
    stored: BTreeMap<u16, Stored>,
    configs: BTreeMap<u8, ReportConfig>,
    triggered: BTreeMap<u8, Triggered>,
    entering: BTreeMap<u8, VecDeque<Pending>>,
    leaving: BTreeMap<u8, VecDeque<Pending>>,
    timers: Vec<Timer>,
    next_seq: u64,
}

impl Default for UeMeasurements {
    fn default() -> Self {
        UeMeasurements {
            a_rsrp: 0.5,
            a_rsrq: 0.5,
            stored: BTreeMap::new(),
            configs: BTreeMap::new(),
            triggered: BTreeMap::new(),
            entering: BTreeMap::new(),
            leaving: BTreeMap::new(),
            timers: Vec::new(),
            next_seq: 0,
        }
    }
}

/// What one evaluation found: cells entering and leaving.
#[derive(Default)]
struct Found {
    entering: Vec<u16>,
    leaving: Vec<u16>,
}

impl UeMeasurements {
    /// Applies a measurement configuration (ns-3's `ApplyMeasConfig` of a complete one): the
    /// filter coefficients k (layer-3 filtering with a = 1/2^(k/4)) and the measurement
    /// identities with their reporting configurations. Reports in progress are dropped.
    pub fn configure(&mut self, k_rsrp: u8, k_rsrq: u8, ids: Vec<(u8, ReportConfig)>) {
        self.a_rsrp = 0.5f64.powf(f64::from(k_rsrp) / 4.0);
        self.a_rsrq = 0.5f64.powf(f64::from(k_rsrq) / 4.0);
        self.configs = ids.into_iter().collect();
        self.triggered.clear();
        self.entering = self.configs.keys().map(|&id| (id, VecDeque::new())).collect();
        self.leaving = self.entering.clone();
    }

    /// Forgets the configuration and every report (leaving the connection).
    pub fn clear(&mut self) {
        self.configs.clear();
        self.triggered.clear();
        self.entering.clear();
        self.leaving.clear();
    }

    /// Forgets every cell's stored measurements (ns-3 on leaving connected mode).
    pub fn forget_cells(&mut self) {
        self.stored.clear();
    }

    /// The measurement identities configured.
    pub fn meas_ids(&self) -> Vec<u8> {
        self.configs.keys().copied().collect()
    }

    /// A PHY measurement of `cell` (RSRP dBm, RSRQ dB), layer-3 filtered when `filtered`
    /// (connected); the first of a cell is kept as it is.
    pub fn save(&mut self, cell: u16, rsrp: f64, rsrq: f64, filtered: bool) {
        let (a_rsrp, a_rsrq) = (self.a_rsrp, self.a_rsrq);
        match self.stored.get_mut(&cell) {
            Some(s) if filtered => {
                s.rsrp = (1.0 - a_rsrp) * s.rsrp + a_rsrp * rsrp;
                s.rsrq = if s.rsrq.is_nan() { rsrq } else { (1.0 - a_rsrq) * s.rsrq + a_rsrq * rsrq };
            }
            Some(s) => *s = Stored { rsrp, rsrq },
            None => {
                self.stored.insert(cell, Stored { rsrp, rsrq });
            }
        }
    }

    /// The stored RSRP (dBm) of `cell`.
    pub fn rsrp(&self, cell: u16) -> Option<f64> {
        self.stored.get(&cell).map(|s| s.rsrp)
    }

    /// Evaluates measurement identity `meas_id` with `serving` as the serving cell (ns-3's
    /// `MeasurementReportTriggering`); returns the reports sent at once (report-on-leave).
    pub fn evaluate(&mut self, meas_id: u8, serving: u16) -> Vec<MeasurementReport> {
        let Some(config) = self.configs.get(&meas_id).copied() else { return Vec::new() };
        let Some(&ms) = self.stored.get(&serving) else { return Vec::new() };
        let value = |s: &Stored| if config.quantity == Quantity::Rsrp { s.rsrp } else { s.rsrq };
        let threshold = |range: u8| match config.quantity {
            Quantity::Rsrp => rsrp_dbm(range),
            Quantity::Rsrq => rsrq_db(range),
        };
        let hys = f64::from(config.hysteresis) * 0.5;
        let ttt = config.time_to_trigger > Time::ZERO;
        let listed = self.triggered.contains_key(&meas_id);
        let has = |s: &Self, cell: u16| s.triggered.get(&meas_id).is_some_and(|t| t.cells.contains(&cell));
        let neighbours: Vec<(u16, f64)> =
            self.stored.iter().filter(|(&c, _)| c != serving).map(|(&c, s)| (c, value(s))).collect();
        let mut found = Found::default();
        let (mp, t1, t2) = (value(&ms), threshold(config.threshold1), threshold(config.threshold2));
        match config.event {
            Event::A1 | Event::A2 => {
                let better = config.event == Event::A1;
                // A1: Ms − Hys > Thresh enters, Ms + Hys < Thresh leaves; A2 the other way.
                let (enter, leave) =
                    if better { (mp - hys > t1, mp + hys < t1) } else { (mp + hys < t1, mp - hys > t1) };
                if enter && !listed {
                    found.entering.push(serving);
                } else if !enter && ttt {
                    self.cancel(TimerKind::Enter, meas_id, None);
                }
                if leave && listed {
                    found.leaving.push(serving);
                } else if !leave && ttt {
                    self.cancel(TimerKind::Leave, meas_id, None);
                }
            }
            Event::A3 | Event::A4 => {
                // A3: Mn − Hys > Mp + Off; A4: Mn − Hys > Thresh (no frequency or cell offsets).
                let reference =
                    if config.event == Event::A3 { mp + f64::from(config.a3_offset) * 0.5 } else { t1 };
                for &(cell, mn) in &neighbours {
                    if mn - hys > reference {
                        if !has(self, cell) {
                            found.entering.push(cell);
                        }
                    } else if ttt {
                        self.cancel(TimerKind::Enter, meas_id, Some(cell));
                    }
                    if mn + hys < reference {
                        if has(self, cell) {
                            found.leaving.push(cell);
                        }
                    } else if ttt {
                        self.cancel(TimerKind::Leave, meas_id, Some(cell));
                    }
                }
            }
            Event::A5 => {
                // Enters: Mp + Hys < Thresh1 and Mn − Hys > Thresh2; leaves: Mp − Hys > Thresh1
                // (every triggered cell) or Mn + Hys < Thresh2.
                if mp + hys < t1 {
                    for &(cell, mn) in &neighbours {
                        if mn - hys > t2 {
                            if !has(self, cell) {
                                found.entering.push(cell);
                            }
                        } else if ttt {
                            self.cancel(TimerKind::Enter, meas_id, Some(cell));
                        }
                    }
                } else if ttt {
                    self.cancel(TimerKind::Enter, meas_id, None);
                }
                if listed {
                    if mp - hys > t1 {
                        found.leaving.extend(neighbours.iter().map(|n| n.0).filter(|&c| has(self, c)));
                    } else {
                        if ttt {
                            self.cancel(TimerKind::Leave, meas_id, None);
                        }
                        let gone = neighbours.iter().filter(|&&(c, mn)| has(self, c) && mn + hys < t2);
                        found.leaving.extend(gone.map(|n| n.0).collect::<Vec<_>>());
                    }
                }
            }
        }
        let mut reports = Vec::new();
        if !found.entering.is_empty() {
            if ttt {
                self.pend(TimerKind::Enter, meas_id, found.entering, config.time_to_trigger);
            } else {
                self.add(meas_id, &found.entering, false);
            }
        }
        if !found.leaving.is_empty() {
            let on_leave = config.event == Event::A3 && config.report_on_leave;
            if ttt {
                self.pend(TimerKind::Leave, meas_id, found.leaving, config.time_to_trigger);
            } else {
                reports.extend(self.erase(meas_id, &found.leaving, on_leave, false, serving));
            }
        }
        reports
    }

    /// A timer fired; returns the reports it sends.
    pub fn fire(&mut self, kind: TimerKind, meas_id: u8, seq: u64, serving: u16) -> Vec<MeasurementReport> {
        match kind {
            TimerKind::Report => {
                let due = self.triggered.get(&meas_id).is_some_and(|t| t.report_seq == Some(seq));
                if due {
                    self.report(meas_id, serving).into_iter().collect()
                } else {
                    Vec::new()
                }
            }
            TimerKind::Enter | TimerKind::Leave => {
                let queue = if kind == TimerKind::Enter { &self.entering } else { &self.leaving };
                let Some(cells) = queue
                    .get(&meas_id)
                    .and_then(|q| q.iter().find(|p| p.seq == seq))
                    .map(|p| p.cells.clone())
                else {
                    return Vec::new();
                };
                if kind == TimerKind::Enter {
                    self.add(meas_id, &cells, true);
                    Vec::new()
                } else {
                    let on_leave =
                        self.configs.get(&meas_id).is_some_and(|c| c.event == Event::A3 && c.report_on_leave);
                    self.erase(meas_id, &cells, on_leave, true, serving)
                }
            }
        }
    }

    /// The timers asked for since the last call.
    pub fn take_timers(&mut self) -> Vec<Timer> {
        std::mem::take(&mut self.timers)
    }

    fn timer(&mut self, delay: Time, kind: TimerKind, meas_id: u8) -> u64 {
        self.next_seq += 1;
        let seq = self.next_seq;
        self.timers.push(Timer { delay, kind, meas_id, seq });
        seq
    }

    fn pend(&mut self, kind: TimerKind, meas_id: u8, cells: Vec<u16>, delay: Time) {
        let seq = self.timer(delay, kind, meas_id);
        let queue = if kind == TimerKind::Enter { &mut self.entering } else { &mut self.leaving };
        queue.entry(meas_id).or_default().push_back(Pending { seq, cells });
    }

    /// ns-3's `CancelEnteringTrigger` / `CancelLeavingTrigger`: every pending trigger of
    /// `meas_id`, or only `cell` out of each (a trigger left without cells goes).
    fn cancel(&mut self, kind: TimerKind, meas_id: u8, cell: Option<u16>) {
        let queue = if kind == TimerKind::Enter { &mut self.entering } else { &mut self.leaving };
        let Some(q) = queue.get_mut(&meas_id) else { return };
        match cell {
            None => q.clear(),
            Some(c) => {
                q.iter_mut().for_each(|p| p.cells.retain(|&x| x != c));
                q.retain(|p| !p.cells.is_empty());
            }
        }
    }

    /// ns-3's `VarMeasReportListAdd`: the cells join the triggered list; the first report
    /// follows unless reports already run. `delayed`: called by a time-to-trigger, whose
    /// trigger goes (and later ones for the same cells).
    fn add(&mut self, meas_id: u8, cells: &[u16], delayed: bool) {
        let t = self.triggered.entry(meas_id).or_default();
        t.cells.extend(cells.iter().copied());
        if t.report_seq.is_none() {
            t.reports_sent = 0;
            let seq = self.timer(FIRST_REPORT_DELAY, TimerKind::Report, meas_id);
            if let Some(t) = self.triggered.get_mut(&meas_id) {
                t.report_seq = Some(seq);
            }
        }
        if delayed {
            if let Some(q) = self.entering.get_mut(&meas_id) {
                q.pop_front();
            }
            for &c in cells {
                self.cancel(TimerKind::Enter, meas_id, Some(c));
            }
        }
    }

    /// ns-3's `VarMeasReportListErase`: the cells leave; a report at once if asked; the entry
    /// goes with its last cell.
    fn erase(
        &mut self,
        meas_id: u8,
        cells: &[u16],
        report: bool,
        delayed: bool,
        serving: u16,
    ) -> Vec<MeasurementReport> {
        let Some(t) = self.triggered.get_mut(&meas_id) else { return Vec::new() };
        t.cells.retain(|c| !cells.contains(c));
        let mut out = Vec::new();
        if report {
            out.extend(self.report(meas_id, serving));
        }
        if self.triggered.get(&meas_id).is_some_and(|t| t.cells.is_empty()) {
            self.triggered.remove(&meas_id);
        }
        if delayed {
            if let Some(q) = self.leaving.get_mut(&meas_id) {
                q.pop_front();
            }
            for &c in cells {
                self.cancel(TimerKind::Leave, meas_id, Some(c));
            }
        }
        out
    }

    /// ns-3's `SendMeasurementReport`: the report, and the next one a report interval later.
    fn report(&mut self, meas_id: u8, serving: u16) -> Option<MeasurementReport> {
        let config = *self.configs.get(&meas_id)?;
        let pcell = *self.stored.get(&serving)?;
        let t = self.triggered.get(&meas_id)?;
        let value = |s: &Stored| if config.quantity == Quantity::Rsrp { s.rsrp } else { s.rsrq };
        let mut cells: Vec<(f64, u16)> = t
            .cells
            .iter()
            .filter(|&&c| c != serving)
            .filter_map(|&c| self.stored.get(&c).map(|s| (value(s), c)))
            .collect();
        // Best first; equal values in descending cell order, as ns-3's reversed multimap.
        cells.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)));
        let neighbours = cells
            .iter()
            .take(usize::from(config.max_report_cells))
            .map(|&(_, cell)| {
                let s = self.stored[&cell];
                CellResult { cell, rsrp: rsrp_range(s.rsrp), rsrq: rsrq_range(s.rsrq) }
            })
            .collect();
        let seq = self.timer(config.report_interval, TimerKind::Report, meas_id);
        if let Some(t) = self.triggered.get_mut(&meas_id) {
            t.reports_sent += 1;
            t.report_seq = Some(seq);
        }
        Some(MeasurementReport {
            meas_id,
            pcell_rsrp: rsrp_range(pcell.rsrp),
            pcell_rsrq: rsrq_range(pcell.rsrq),
            neighbours,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// TS 36.133's mappings at their edges.
    #[test]
    fn ranges() {
        assert_eq!(
            (rsrp_range(-141.0), rsrp_range(-140.5), rsrp_range(-44.0), rsrp_range(-20.0)),
            (0, 0, 97, 97)
        );
        assert_eq!(rsrp_range(-84.2), 56);
        assert_eq!((rsrq_range(-19.5), rsrq_range(-3.0), rsrq_range(0.0)), (1, 34, 34));
        assert_eq!((rsrp_dbm(57), rsrq_db(32)), (-84.0, -4.0));
    }

    fn machine(config: ReportConfig) -> UeMeasurements {
        let mut m = UeMeasurements::default();
        m.configure(0, 0, vec![(1, config)]);
        m
    }

    /// A2 with hysteresis: enters only below threshold − hysteresis, leaves above threshold +
    /// hysteresis; reports run while it holds.
    #[test]
    fn a2_hysteresis() {
        let a2 = ReportConfig { event: Event::A2, threshold1: 60, hysteresis: 2, ..ReportConfig::default() };
        let mut m = machine(a2); // threshold −81 dBm, hysteresis 1 dB
        m.save(1, -81.5, -5.0, false);
        m.evaluate(1, 1);
        assert!(m.take_timers().is_empty(), "within the hysteresis");
        m.save(1, -82.5, -5.0, false);
        m.evaluate(1, 1);
        let t = m.take_timers();
        assert_eq!((t.len(), t[0].kind), (1, TimerKind::Report));
        assert_eq!(m.fire(TimerKind::Report, 1, t[0].seq, 1).len(), 1);
        m.save(1, -80.5, -5.0, false);
        m.evaluate(1, 1);
        // Still triggered: the next report is due.
        let next = m.take_timers()[0];
        m.save(1, -79.5, -5.0, false);
        m.evaluate(1, 1);
        assert!(m.fire(TimerKind::Report, 1, next.seq, 1).is_empty(), "left: no more reports");
    }

    /// A3 with a time-to-trigger: a neighbour must stay better for the whole time; one that
    /// falls back cancels its trigger.
    #[test]
    fn a3_time_to_trigger() {
        let a3 = ReportConfig {
            event: Event::A3,
            a3_offset: 2,
            time_to_trigger: Time::from_millis(256),
            ..ReportConfig::default()
        };
        let mut m = machine(a3);
        m.save(1, -90.0, -8.0, false);
        m.save(2, -88.0, -7.0, false); // 2 dB better than the serving cell's, offset 1 dB
        m.evaluate(1, 1);
        let t = m.take_timers();
        assert_eq!((t[0].kind, t[0].delay), (TimerKind::Enter, Time::from_millis(256)));
        m.save(2, -90.5, -9.0, false);
        m.evaluate(1, 1);
        assert!(m.fire(TimerKind::Enter, 1, t[0].seq, 1).is_empty());
        assert!(m.take_timers().is_empty(), "cancelled: nothing triggered");
        m.save(2, -85.0, -6.0, false);
        m.evaluate(1, 1);
        let t = m.take_timers()[0];
        m.fire(TimerKind::Enter, 1, t.seq, 1);
        let first = m.take_timers()[0];
        let r = m.fire(TimerKind::Report, 1, first.seq, 1).pop().expect("a report");
        assert_eq!(
            r.neighbours,
            vec![CellResult { cell: 2, rsrp: rsrp_range(-85.0), rsrq: rsrq_range(-6.0) }]
        );
    }

    /// Layer-3 filtering: F = (1 − a) F + a M with a = 1/2 for k = 4, the first value as it is.
    #[test]
    fn layer3_filter() {
        let mut m = UeMeasurements::default();
        m.configure(4, 4, Vec::new());
        m.save(1, -80.0, -5.0, true);
        m.save(1, -90.0, -7.0, true);
        assert_eq!(m.rsrp(1), Some(-85.0));
        m.save(1, -90.0, -7.0, false);
        assert_eq!(m.rsrp(1), Some(-90.0));
    }

    /// A5 and A4 report the triggered neighbours best first, at most `max_report_cells`.
    #[test]
    fn a5_reports_best_first() {
        let a5 = ReportConfig {
            event: Event::A5,
            threshold1: rsrp_range(-85.0),
            threshold2: rsrp_range(-95.0),
            max_report_cells: 2,
            ..ReportConfig::default()
        };
        let mut m = machine(a5);
        m.save(1, -90.0, -8.0, false);
        for (cell, rsrp) in [(2, -93.0), (3, -91.0), (4, -92.0), (5, -99.0)] {
            m.save(cell, rsrp, -10.0, false);
        }
        m.evaluate(1, 1);
        let t = m.take_timers()[0];
        let r = m.fire(TimerKind::Report, 1, t.seq, 1).pop().expect("a report");
        assert_eq!(r.neighbours.iter().map(|c| c.cell).collect::<Vec<_>>(), vec![3, 4]);
        // The serving cell recovers: every neighbour leaves.
        m.save(1, -80.0, -6.0, false);
        m.evaluate(1, 1);
        let next = m.take_timers()[0];
        assert!(m.fire(TimerKind::Report, 1, next.seq, 1).is_empty());
    }
}
