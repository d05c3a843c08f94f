//! ns-3's `RadioBearerStatsCalculator`: per bearer (IMSI and logical channel) and epoch, the
//! PDUs and bytes an RLC (or PDCP) layer sent and received in each direction, and the delay
//! and size of those received (mean, standard deviation, minimum, maximum), written as ns-3
//! writes `DlRlcStats.txt` / `UlRlcStats.txt` (and the PDCP twins): one tab-separated line per
//! bearer active in the epoch, numbers as C++ streams print them.
//!
//! ```
//! use iodsim_models::lte::stats::ostream_f64;
//! assert_eq!(ostream_f64(0.0047142857), "0.00471429");
//! assert_eq!(ostream_f64(439200.0), "439200");
//! assert_eq!(ostream_f64(1.5e-7), "1.5e-07");
//! ```

use iodsim_core::{Simulation, Time};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::rc::Rc;

/// A time in seconds exactly as ns-3's `Time::GetSeconds` gives it: nanoseconds times ns-3's
/// 64.64 fixed-point inverse of 1e9 (rounded up, as `int64x64_t::Invert` leaves it), then the
/// fixed-point value through x87 extended precision to a double. It differs from `ns / 1e9`
/// in the last bits, which shows in six-digit columns (0.00121428 where `ns / 1e9` prints
/// 0.00121429).
pub(crate) fn ns3_seconds(t: Time) -> f64 {
    const INVERSE: u128 = u128::MAX / 1_000_000_000 + 1;
    let ns = t.as_nanos();
    let n = u128::from(ns.unsigned_abs());
    let (high, low) = (INVERSE >> 64, INVERSE & u128::from(u64::MAX));
    let fixed = n * high + ((n * low) >> 64);
    // The long double holds 64 significant bits; the double then takes 53.
    let seconds = round_to_bits(round_to_bits(fixed, 64), 53) as f64 / 2f64.powi(64);
    if ns < 0 {
        -seconds
    } else {
        seconds
    }
}

/// `v` rounded to `bits` significant bits, to nearest, ties to even.
fn round_to_bits(v: u128, bits: u32) -> u128 {
    let width = 128 - v.leading_zeros();
    if width <= bits {
        return v;
    }
    let drop = width - bits;
    let (kept, rest, half) = (v >> drop, v & ((1 << drop) - 1), 1u128 << (drop - 1));
    let up = rest > half || (rest == half && kept & 1 == 1);
    (kept + u128::from(up)) << drop
}

/// The calculators a simulation's LTE helper enabled: the bearers set up afterwards report to
/// them (a per-simulation extension, as ns-3's helper keeps them).
#[derive(Debug, Default)]
pub(crate) struct LteStats {
    pub(crate) rlc: Option<Rc<RefCell<RadioBearerStatsCalculator>>>,
    pub(crate) pdcp: Option<Rc<RefCell<RadioBearerStatsCalculator>>>,
    pub(crate) mac: Option<Rc<RefCell<MacStatsCalculator>>>,
    pub(crate) phy: Option<Rc<RefCell<PhyStatsCalculator>>>,
}

/// ns-3's PHY statistics (`PhyStatsCalculator`, `PhyTxStatsCalculator`,
/// `PhyRxStatsCalculator`): `DlRsrpSinrStats.txt`, `UlSinrStats.txt`,
/// `UlInterferenceStats.txt`, `DlTxPhyStats.txt`, `DlRxPhyStats.txt`, `UlTxPhyStats.txt`,
/// `UlRxPhyStats.txt`, line for line as ns-3 writes them.
#[derive(Debug)]
pub struct PhyStatsCalculator {
    files: [(String, &'static str); 7],
    /// Each connected UE's IMSI by cell and RNTI (ns-3 finds them by the eNB RRC's UE map).
    imsis: BTreeMap<(u16, u16), u64>,
}

/// One transport block sent or received, for the PHY statistics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PhyBlock {
    /// Milliseconds.
    pub ms: i64,
    /// The cell.
    pub cell: u16,
    /// The UE's IMSI.
    pub imsi: u64,
    /// The UE.
    pub rnti: u16,
    /// MCS.
    pub mcs: u8,
    /// Size (bytes).
    pub size: u16,
    /// Redundancy version.
    pub rv: u8,
    /// New data.
    pub ndi: bool,
}

impl Default for PhyStatsCalculator {
    fn default() -> Self {
        PhyStatsCalculator {
            files: [
                (
                    "% time\tcellId\tIMSI\tRNTI\trsrp\tsinr\tComponentCarrierId\n".into(),
                    "DlRsrpSinrStats.txt",
                ),
                ("% time\tcellId\tIMSI\tRNTI\tsinrLinear\tcomponentCarrierId\n".into(), "UlSinrStats.txt"),
                ("% time\tcellId\tInterference\n".into(), "UlInterferenceStats.txt"),
                ("% time\tcellId\tIMSI\tRNTI\tlayer\tmcs\tsize\trv\tndi\tccId\n".into(), "DlTxPhyStats.txt"),
                (
                    "% time\tcellId\tIMSI\tRNTI\ttxMode\tlayer\tmcs\tsize\trv\tndi\tcorrect\tccId\n".into(),
                    "DlRxPhyStats.txt",
                ),
                ("% time\tcellId\tIMSI\tRNTI\tlayer\tmcs\tsize\trv\tndi\tccId\n".into(), "UlTxPhyStats.txt"),
                (
                    "% time\tcellId\tIMSI\tRNTI\tlayer\tmcs\tsize\trv\tndi\tcorrect\tccId\n".into(),
                    "UlRxPhyStats.txt",
                ),
            ],
            imsis: BTreeMap::new(),
        }
    }
}

impl PhyStatsCalculator {
    /// Learns that `rnti` in `cell` is `imsi` (at RRC connection).
    pub(crate) fn register(&mut self, cell: u16, rnti: u16, imsi: u64) {
        self.imsis.insert((cell, rnti), imsi);
    }

    /// The IMSI of `rnti` in `cell`, 0 if not connected.
    pub(crate) fn imsi(&self, cell: u16, rnti: u16) -> u64 {
        self.imsis.get(&(cell, rnti)).copied().unwrap_or(0)
    }

    /// A serving-cell RSRP (W per resource element) and average SINR (linear) sample.
    pub fn dl_rsrp_sinr(&mut self, now: Time, cell: u16, imsi: u64, rnti: u16, rsrp: f64, sinr: f64) {
        let g = ostream_f64;
        let _ = writeln!(
            self.files[0].0,
            "{}\t{cell}\t{imsi}\t{rnti}\t{}\t{}\t0",
            g(ns3_seconds(now)),
            g(rsrp),
            g(sinr)
        );
    }

    /// A UE's SRS SINR (linear) at its eNB.
    pub fn ul_sinr(&mut self, now: Time, cell: u16, imsi: u64, rnti: u16, sinr: f64) {
        let g = ostream_f64;
        let _ = writeln!(self.files[1].0, "{}\t{cell}\t{imsi}\t{rnti}\t{}\t0", g(ns3_seconds(now)), g(sinr));
    }

    /// The interference and noise (W/Hz) per block of an uplink reception.
    pub fn ul_interference(&mut self, now: Time, cell: u16, per_block: &[f64]) {
        let t = &mut self.files[2].0;
        let _ = write!(t, "{}\t{cell}\t", ostream_f64(ns3_seconds(now)));
        for v in per_block {
            let _ = write!(t, "{} ", ostream_f64(*v));
        }
        t.push('\n');
    }

    /// A downlink block sent.
    pub fn dl_tx(&mut self, b: PhyBlock) {
        self.block(3, b, false, None);
    }

    /// A downlink block received (or not).
    pub fn dl_rx(&mut self, b: PhyBlock, correct: bool) {
        self.block(4, b, true, Some(correct));
    }

    /// An uplink block sent.
    pub fn ul_tx(&mut self, b: PhyBlock) {
        self.block(5, b, false, None);
    }

    /// An uplink block received (or not).
    pub fn ul_rx(&mut self, b: PhyBlock, correct: bool) {
        self.block(6, b, false, Some(correct));
    }

    /// One line of a block file: time, cell, IMSI, RNTI, [transmission mode,] layer, MCS,
    /// size, RV, NDI, [correct,] component carrier (mode, layer and carrier always 0 here).
    fn block(&mut self, file: usize, b: PhyBlock, tx_mode: bool, correct: Option<bool>) {
        let t = &mut self.files[file].0;
        let _ = write!(t, "{}\t{}\t{}\t{}\t", b.ms, b.cell, b.imsi, b.rnti);
        if tx_mode {
            t.push_str("0\t");
        }
        let _ = write!(t, "0\t{}\t{}\t{}\t{}\t", b.mcs, b.size, b.rv, u8::from(b.ndi));
        if let Some(c) = correct {
            let _ = write!(t, "{}\t", u8::from(c));
        }
        t.push_str("0\n");
    }

    /// Each file's name and text so far.
    pub fn files(&self) -> impl Iterator<Item = (&'static str, &str)> {
        self.files.iter().map(|(t, n)| (*n, t.as_str()))
    }
}

/// Starts PHY statistics in `sim` (ns-3 `LteHelper::EnablePhyTraces`) for the devices
/// installed from now on.
pub fn enable_phy_stats(sim: &mut Simulation) -> Rc<RefCell<PhyStatsCalculator>> {
    let calc = Rc::new(RefCell::new(PhyStatsCalculator::default()));
    sim.extension_mut::<LteStats>().phy = Some(Rc::clone(&calc));
    calc
}

/// ns-3's `MacStatsCalculator`: a line per downlink assignment and uplink grant an eNB MAC
/// makes (`DlMacStats.txt`, `UlMacStats.txt`).
#[derive(Debug)]
pub struct MacStatsCalculator {
    dl_text: String,
    ul_text: String,
}

impl Default for MacStatsCalculator {
    fn default() -> Self {
        MacStatsCalculator {
            dl_text: "% time\tcellId\tIMSI\tframe\tsframe\tRNTI\tmcsTb1\tsizeTb1\tmcsTb2\tsizeTb2\tccId\n"
                .into(),
            ul_text: "% time\tcellId\tIMSI\tframe\tsframe\tRNTI\tmcs\tsize\tccId\n".into(),
        }
    }
}

/// One scheduling decision: when, where, for whom, in which subframe, at which MCS and size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scheduled {
    /// When the MAC decided.
    pub now: Time,
    /// The cell.
    pub cell: u16,
    /// The UE's IMSI (0 before its connection).
    pub imsi: u64,
    /// The MAC's frame and subframe.
    pub frame: u32,
    /// Subframe, 1 to 10.
    pub subframe: u32,
    /// The UE.
    pub rnti: u16,
    /// MCS.
    pub mcs: u8,
    /// Transport block size (bytes).
    pub size: u16,
}

impl MacStatsCalculator {
    /// A downlink assignment (one block; the second of MIMO is 0 0).
    pub fn dl(&mut self, s: Scheduled) {
        let _ = writeln!(
            self.dl_text,
            "{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t0\t0\t0",
            ostream_f64(ns3_seconds(s.now)),
            s.cell,
            s.imsi,
            s.frame,
            s.subframe,
            s.rnti,
            s.mcs,
            s.size
        );
    }

    /// An uplink grant.
    pub fn ul(&mut self, s: Scheduled) {
        let _ = writeln!(
            self.ul_text,
            "{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t0",
            ostream_f64(ns3_seconds(s.now)),
            s.cell,
            s.imsi,
            s.frame,
            s.subframe,
            s.rnti,
            s.mcs,
            s.size
        );
    }

    /// `DlMacStats.txt` so far.
    pub fn dl_text(&self) -> &str {
        &self.dl_text
    }

    /// `UlMacStats.txt` so far.
    pub fn ul_text(&self) -> &str {
        &self.ul_text
    }
}

/// Starts MAC statistics in `sim` (ns-3 `LteHelper::EnableMacTraces`) for the eNBs installed
/// from now on.
pub fn enable_mac_stats(sim: &mut Simulation) -> Rc<RefCell<MacStatsCalculator>> {
    let calc = Rc::new(RefCell::new(MacStatsCalculator::default()));
    sim.extension_mut::<LteStats>().mac = Some(Rc::clone(&calc));
    calc
}

/// Starts RLC statistics in `sim` (ns-3 `LteHelper::EnableRlcTraces`): every bearer set up
/// from now on reports its PDUs; each epoch's lines are written at its end, the last one when
/// the simulation is destroyed or [`RadioBearerStatsCalculator::finish`] is called.
pub fn enable_rlc_stats(
    sim: &mut Simulation,
    start: Time,
    epoch: Time,
) -> Rc<RefCell<RadioBearerStatsCalculator>> {
    let calc = Rc::new(RefCell::new(RadioBearerStatsCalculator::new(start, epoch)));
    sim.extension_mut::<LteStats>().rlc = Some(Rc::clone(&calc));
    schedule_epoch(sim, Rc::clone(&calc));
    calc
}

/// Starts PDCP statistics in `sim` (ns-3 `LteHelper::EnablePdcpTraces`: `DlPdcpStats.txt`,
/// `UlPdcpStats.txt`), as [`enable_rlc_stats`].
pub fn enable_pdcp_stats(
    sim: &mut Simulation,
    start: Time,
    epoch: Time,
) -> Rc<RefCell<RadioBearerStatsCalculator>> {
    let calc = Rc::new(RefCell::new(RadioBearerStatsCalculator::new(start, epoch)));
    sim.extension_mut::<LteStats>().pdcp = Some(Rc::clone(&calc));
    schedule_epoch(sim, Rc::clone(&calc));
    calc
}

fn schedule_epoch(sim: &mut Simulation, calc: Rc<RefCell<RadioBearerStatsCalculator>>) {
    let at = calc.borrow().epoch_end();
    let _ = sim.schedule_at(at, move |s| {
        calc.borrow_mut().end_epoch();
        schedule_epoch(s, calc);
    });
}

/// A double as a C++ `ostream` prints it by default (`%g`, 6 significant digits).
pub fn ostream_f64(v: f64) -> String {
    if v == 0.0 {
        return if v.is_sign_negative() { "-0".into() } else { "0".into() };
    }
    if !v.is_finite() {
        return if v.is_nan() {
            "nan".into()
        } else if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    // The exponent of the value rounded to 6 significant digits decides the notation.
    let sci = format!("{v:.5e}");
    let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let trim = |s: &str| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s.to_string()
        }
    };
    if !(-4..6).contains(&exp) {
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{}e{sign}{:02}", trim(mantissa), exp.abs())
    } else {
        let decimals = (5 - exp).max(0) as usize;
        trim(&format!("{v:.decimals$}"))
    }
}

/// ns-3's `MinMaxAvgTotalCalculator`: count, minimum, maximum and Knuth's running mean and
/// variance (the same operations, so the same doubles).
#[derive(Clone, Copy, Debug, Default)]
struct Running {
    count: u64,
    min: f64,
    max: f64,
    mean: f64,
    s: f64,
}

impl Running {
    fn update(&mut self, x: f64) {
        self.count += 1;
        if self.count == 1 {
            (self.min, self.max, self.mean, self.s) = (x, x, x, 0.0);
            return;
        }
        self.min = self.min.min(x);
        self.max = self.max.max(x);
        let previous = self.mean;
        self.mean = previous + (x - previous) / self.count as f64;
        self.s += (x - previous) * (x - self.mean);
    }

    fn stddev(&self) -> f64 {
        if self.count <= 1 {
            0.0
        } else {
            (self.s / (self.count - 1) as f64).sqrt()
        }
    }
}

/// One direction's counters of an epoch, per (IMSI, LCID).
#[derive(Debug, Default)]
struct Direction {
    cell: BTreeMap<(u64, u8), u16>,
    tx_packets: BTreeMap<(u64, u8), u32>,
    tx_bytes: BTreeMap<(u64, u8), u64>,
    rx_packets: BTreeMap<(u64, u8), u32>,
    rx_bytes: BTreeMap<(u64, u8), u64>,
    delay: BTreeMap<(u64, u8), Running>,
    size: BTreeMap<(u64, u8), Running>,
}

/// Which bearer a PDU belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BearerKey {
    /// The serving cell.
    pub cell: u16,
    /// The UE's IMSI.
    pub imsi: u64,
    /// The UE's RNTI.
    pub rnti: u16,
    /// The logical channel.
    pub lcid: u8,
}

/// The calculator of one layer (RLC or PDCP).
#[derive(Debug)]
pub struct RadioBearerStatsCalculator {
    start: Time,
    epoch: Time,
    /// The RNTI of each bearer, from its last transmission (ns-3's `m_flowId`).
    flow: BTreeMap<(u64, u8), u16>,
    dl: Direction,
    ul: Direction,
    dl_text: String,
    ul_text: String,
    pending: bool,
}

const HEADER: &str =
    "% start\tend\tCellId\tIMSI\tRNTI\tLCID\tnTxPDUs\tTxBytes\tnRxPDUs\tRxBytes\tdelay\tstdDev\tmin\tmax\tPduSize\tstdDev\tmin\tmax\n";

impl RadioBearerStatsCalculator {
    /// A calculator whose first epoch starts at `start` and lasts `epoch` (ns-3's
    /// `StartTime` 0 s and `EpochDuration` 0.25 s by default).
    pub fn new(start: Time, epoch: Time) -> RadioBearerStatsCalculator {
        RadioBearerStatsCalculator {
            start,
            epoch,
            flow: BTreeMap::new(),
            dl: Direction::default(),
            ul: Direction::default(),
            dl_text: HEADER.to_string(),
            ul_text: HEADER.to_string(),
            pending: false,
        }
    }

    /// When the current epoch ends.
    pub fn epoch_end(&self) -> Time {
        self.start + self.epoch
    }

    /// A PDU of `bearer` sent (`downlink`: at the eNB, else at the UE).
    pub fn tx_pdu(&mut self, now: Time, downlink: bool, bearer: BearerKey, bytes: u32) {
        let key = (bearer.imsi, bearer.lcid);
        if now >= self.start {
            let d = if downlink { &mut self.dl } else { &mut self.ul };
            d.cell.insert(key, bearer.cell);
            self.flow.insert(key, bearer.rnti);
            *d.tx_packets.entry(key).or_default() += 1;
            *d.tx_bytes.entry(key).or_default() += u64::from(bytes);
        }
        self.pending = true;
    }

    /// A PDU of `bearer` received (`downlink`: at the UE, else at the eNB) after `delay_ns`.
    pub fn rx_pdu(&mut self, now: Time, downlink: bool, bearer: BearerKey, bytes: u32, delay_ns: u64) {
        let key = (bearer.imsi, bearer.lcid);
        if now >= self.start {
            let d = if downlink { &mut self.dl } else { &mut self.ul };
            d.cell.insert(key, bearer.cell);
            *d.rx_packets.entry(key).or_default() += 1;
            *d.rx_bytes.entry(key).or_default() += u64::from(bytes);
            d.delay.entry(key).or_default().update(delay_ns as f64);
            d.size.entry(key).or_default().update(f64::from(bytes));
        }
        self.pending = true;
    }

    /// The epoch ended: its lines are written and the next one starts.
    pub fn end_epoch(&mut self) {
        self.write();
        self.start += self.epoch;
    }

    /// The simulation ended: what is pending is written (ns-3 writes it when disposed).
    pub fn finish(&mut self) {
        if self.pending {
            self.write();
        }
    }

    fn write(&mut self) {
        let end = self.start + self.epoch;
        let (start, flow) = (self.start, &self.flow);
        for (d, text) in [(&mut self.ul, &mut self.ul_text), (&mut self.dl, &mut self.dl_text)] {
            let mut keys: Vec<(u64, u8)> = d.tx_packets.keys().copied().collect();
            keys.extend(d.rx_packets.keys().filter(|k| !d.tx_packets.contains_key(k)));
            for key in keys {
                let g = |v: f64| ostream_f64(v);
                let _ = write!(
                    text,
                    "{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t",
                    g(ns3_seconds(start)),
                    g(ns3_seconds(end)),
                    d.cell.get(&key).copied().unwrap_or(0),
                    key.0,
                    flow.get(&key).copied().unwrap_or(0),
                    key.1,
                    d.tx_packets.get(&key).copied().unwrap_or(0),
                    d.tx_bytes.get(&key).copied().unwrap_or(0),
                    d.rx_packets.get(&key).copied().unwrap_or(0),
                    d.rx_bytes.get(&key).copied().unwrap_or(0),
                );
                let delay = d.delay.get(&key).copied().unwrap_or_default();
                let size = d.size.get(&key).copied().unwrap_or_default();
                for v in [delay.mean, delay.stddev(), delay.min, delay.max] {
                    let _ = write!(text, "{}\t", g(v * 1e-9));
                }
                for v in [size.mean, size.stddev(), size.min, size.max] {
                    let _ = write!(text, "{}\t", g(v));
                }
                text.push('\n');
            }
            *d = Direction::default();
        }
        self.pending = false;
    }

    /// The downlink file's text so far.
    pub fn dl_text(&self) -> &str {
        &self.dl_text
    }

    /// The uplink file's text so far.
    pub fn ul_text(&self) -> &str {
        &self.ul_text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ns-3's seconds, printed as its statistics print them (values from ns-3.37's files).
    #[test]
    fn ns3_seconds_as_ns3_prints_them() {
        for (ns, printed) in [
            (214_285, "0.000214285"),
            (1_214_285, "0.00121428"),
            (2_214_285, "0.00221428"),
            (10_214_285, "0.0102143"),
            (32_928_571, "0.0329286"),
            (300_000_000, "0.3"),
            (700_000_000, "0.7"),
            (2_700_214_285, "2.70021"),
        ] {
            assert_eq!(ostream_f64(ns3_seconds(Time::from_nanos(ns))), printed, "{ns} ns");
        }
        assert_eq!(ns3_seconds(Time::from_nanos(-300_000_000)), -ns3_seconds(Time::from_nanos(300_000_000)));
        assert!((ns3_seconds(Time::from_secs_f64(1234.5)) - 1234.5).abs() < 1e-9);
    }

    #[test]
    fn cpp_formatting() {
        for (v, s) in [
            (0.3, "0.3"),
            (0.7, "0.7"),
            (0.003, "0.003"),
            (2196.0, "2196"),
            (0.00471429, "0.00471429"),
            (123456.0, "123456"),
            (1234567.0, "1.23457e+06"),
            (0.0001, "0.0001"),
            (0.00001234, "1.234e-05"),
            (0.0, "0"),
        ] {
            assert_eq!(ostream_f64(v), s, "{v}");
        }
    }

    #[test]
    fn running_statistics_as_ns3() {
        let mut r = Running::default();
        for x in [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0] {
            r.update(x);
        }
        assert_eq!((r.count, r.min, r.max, r.mean), (8, 2.0, 9.0, 5.0));
        assert!((r.stddev() - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
    }
}
