//! `ns3::MinstrelHtWifiManager`: Minstrel for HT, VHT and HE devices (the Linux minstrel_ht
//! algorithm), as ns-3.37 implements it for frames sent one MPDU at a time.
//!
//! The modes are arranged in **groups**: one per stream count, guard interval and width of the
//! newest family the device has (HT for 802.11n, VHT for 802.11ac, HE for 802.11ax, as ns-3's
//! `UseLatestAmendmentOnly`), each holding that family's MCSs, ordered as ns-3 numbers them
//! (width, then guard interval, then streams). The peer is taken to be like this device (the
//! same standard, width, streams and guard intervals), as in the cells of a scenario.
//!
//! Each rate's airtime is ns-3's estimate for a `PacketLength`-byte MPDU opening an A-MPDU
//! (fractional symbols, a 68 µs block ACK). Every `UpdateStatistics` (50 ms, checked when a
//! frame's outcome is known) the success ratio of each rate in the interval (0..100) is folded
//! into a floating-point average with `EWMA` % of weight for the past, and the rates are
//! ranked by throughput (the average, capped at 90 and zero under 10, over the airtime): the
//! best, the second best and the most reliable (the fastest over 75 %). A rate's attempts in
//! the chain are those whose cumulated time with backoff stays under 6 ms (2 to 7).
//!
//! Each frame goes through a **retry chain**: the best rate, the second best, the most
//! reliable (no lowest-rate stage); when it is used up the frame is dropped (Minstrel's limit
//! replaces `MaxSsrc`/`MaxSlrc`). **Sampling**: after 18 frames at the best rate (the first
//! four frames right after the station starts), the next entry of a shared sampling table
//! (random permutations of the rate ids, `SampleColumn` columns), read round-robin over the
//! groups, is tried once if it is not one of the three chosen rates, not above 95 %, and
//! faster than the second best (slower ones only when unsampled for 20 intervals); then the
//! chain continues at the second best. At most eight samples per group per interval.
//!
//! A station starts at MCS 0 of the first group (20 MHz, one stream, long guard interval),
//! whatever the channel's width, and finds wider groups by sampling, as in ns-3.
//!
//! On a non-HT device the decisions are `ns3::MinstrelWifiManager`'s (with this manager's
//! `LegacyUpdateStatistics`, `LookAroundRate`, `EWMA`, `SampleColumn` and `PacketLength`), as
//! ns-3 does for non-HT peers.

use super::manager::{ManagerCore, WifiRemoteStationManager};
use super::minstrel::{describe_settings, HasMinstrelSettings, MinstrelSettings, MinstrelWifiManager};
use super::mode::{non_ht_modes, ModulationClass, WifiMode};
use super::standard::{WifiPhyBand, WifiStandard};
use super::timing::TxVector;
use crate::network::Mac48Address;
use iodsim_core::random::RandomVariable;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, AttrKind, Object, ObjectType, Time, TracedCallback};

/// The attempt time budget of one rate in the chain.
const SEGMENT: f64 = 6e-3;

/// One group: a family's MCSs at one stream count, guard interval and width.
#[derive(Clone, Debug)]
struct Group {
    class: ModulationClass,
    streams: u8,
    gi_ns: u16,
    width_mhz: u16,
    /// Per rate id: the mode and its airtime estimate (s), `None` where the group has no such
    /// MCS (HT groups beyond MCS 7, VHT combinations the standard excludes).
    rates: Vec<Option<(WifiMode, f64)>>,
}

/// What MinstrelHt knows of one rate towards one peer.
#[derive(Clone, Copy, Debug, Default)]
struct RateStats {
    retry_count: u32,
    retry_updated: bool,
    attempts: u32,
    successes: u32,
    /// Averaged success ratio (0..=100).
    ewma: f64,
    throughput: f64,
    success_hist: u64,
    samples_skipped: u32,
}

/// One peer (ns-3 `MinstrelHtWifiRemoteStation`). Rates are indexed `group · R + rate id`.
#[derive(Clone, Debug, Default)]
struct Station {
    address: Mac48Address,
    next_stats_update: Time,
    txrate: usize,
    max_tp: usize,
    max_tp2: usize,
    max_prob: usize,
    total_packets: u64,
    sample_packets: u64,
    is_sampling: bool,
    long_retry: u32,
    sample_group: usize,
    sample_wait: u32,
    sample_tries: u32,
    sample_count: u32,
    samples_slow: u32,
    /// Per group: the row and column of its next sampling-table entry.
    cursors: Vec<(usize, usize)>,
    rates: Vec<RateStats>,
    /// `sample_table[column][row]`: each column a permutation of the rate ids.
    sample_table: Vec<Vec<usize>>,
}

/// `ns3::MinstrelHtWifiManager`.
#[derive(Debug)]
pub struct MinstrelHtWifiManager {
    core: ManagerCore,
    /// `UpdateStatistics` here is the HT one (50 ms).
    settings: MinstrelSettings,
    legacy_update_interval: Time,
    /// The groups of this device (built at the first station), and rates per group.
    groups: Vec<Group>,
    per_group: usize,
    stations: Vec<Station>,
    /// The non-HT Minstrel serving a non-HT device.
    legacy: Option<Box<MinstrelWifiManager>>,
    rate: TracedCallback<(u64, u64)>,
    last_rate: u64,
}

impl Default for MinstrelHtWifiManager {
    fn default() -> Self {
        MinstrelHtWifiManager {
            core: ManagerCore::default(),
            settings: MinstrelSettings {
                update_interval: Time::from_millis(50),
                ..MinstrelSettings::default()
            },
            legacy_update_interval: Time::from_millis(100),
            groups: Vec::new(),
            per_group: 0,
            stations: Vec::new(),
            legacy: None,
            rate: TracedCallback::default(),
            last_rate: 0,
        }
    }
}

impl HasMinstrelSettings for MinstrelHtWifiManager {
    fn settings(&self) -> &MinstrelSettings {
        &self.settings
    }
    fn settings_mut(&mut self) -> &mut MinstrelSettings {
        &mut self.settings
    }
}

impl Object for MinstrelHtWifiManager {}

impl ObjectType for MinstrelHtWifiManager {
    const NAME: &'static str = "ns3::MinstrelHtWifiManager";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        let t = t.help("Minstrel for HT, VHT and HE devices: the rates in groups of streams, guard interval and width, ranked by measured throughput, a three-stage retry chain, regular samples of the others.")
            .group("Wifi")
            .parent::<dyn WifiRemoteStationManager>()
            .implements::<dyn WifiRemoteStationManager>(|m| m, |m| m)
            .attr_text(
                "UpdateStatistics",
                "How often the success averages of HT/VHT/HE rates are updated.",
                AttrKind::time().min(1e-6),
                "50ms",
                |m| m.settings.update_interval,
                |m, v| m.settings.update_interval = v,
            )
            .attr_text(
                "LegacyUpdateStatistics",
                "How often the success averages are updated on a non-HT device.",
                AttrKind::time().min(1e-6),
                "100ms",
                |m| m.legacy_update_interval,
                |m, v| m.legacy_update_interval = v,
            );
        describe_settings(t).trace("Rate", "The data rate changed (old, new, in bit/s).", |m| &mut m.rate)
    }
}
register_type!(MinstrelHtWifiManager);

/// The family a device's newest amendment gives it, if HT or later.
fn family(core: &ManagerCore) -> Option<ModulationClass> {
    let standard = core.standard?;
    match standard.standard() {
        WifiStandard::Ax => Some(ModulationClass::He),
        WifiStandard::Ac if standard.band() != WifiPhyBand::Band2_4GHz => Some(ModulationClass::Vht),
        WifiStandard::N | WifiStandard::Ac => Some(ModulationClass::Ht),
        _ => None,
    }
}

/// ns-3's airtime estimate of a `bytes`-byte MPDU opening an A-MPDU (seconds): the preamble
/// (HT 16 + 4 + 8 + 4·(1 + LTFs) µs; VHT 16 + 4 + 8 + 4 + 4·LTFs, without VHT-SIG-B as ns-3;
/// HE 16 + 8 + 8 + 4 + 8·LTFs) and
/// the service, data and tail bits over the bits per symbol, in fractional symbols.
fn first_mpdu_time(tx: &TxVector, bytes: u32) -> Option<f64> {
    let rate = tx.data_rate()? as f64;
    let ltfs = f64::from(match tx.nss {
        1 | 2 => tx.nss,
        3 | 4 => 4,
        5 | 6 => 6,
        _ => 8,
    });
    let (preamble_us, symbol_ns) = match tx.mode.modulation_class() {
        ModulationClass::Ht => (28.0 + 4.0 * (1.0 + ltfs), 3200.0 + f64::from(tx.gi_ns)),
        ModulationClass::Vht => (32.0 + 4.0 * ltfs, 3200.0 + f64::from(tx.gi_ns)),
        ModulationClass::He => (36.0 + 8.0 * ltfs, 12_800.0 + f64::from(tx.gi_ns)),
        _ => return None,
    };
    let encoders = match tx.mode.modulation_class() {
        ModulationClass::Ht => (rate / if tx.gi_ns == 800 { 320e6 } else { 350e6 }).ceil(),
        ModulationClass::Vht => (rate / if tx.gi_ns == 800 { 540e6 } else { 600e6 }).ceil(),
        _ => 1.0,
    };
    let bits_per_symbol = rate * symbol_ns * 1e-9;
    let symbols = (16.0 + 8.0 * f64::from(bytes) + 6.0 * encoders) / bits_per_symbol;
    // ns-3 truncates the payload to whole nanoseconds.
    let payload_ns = (symbols * symbol_ns).floor();
    Some(preamble_us * 1e-6 + payload_ns * 1e-9)
}

impl MinstrelHtWifiManager {
    /// The groups of `family` this device has, in ns-3's order (width, guard interval, streams).
    fn build_groups(&mut self, family: ModulationClass) {
        let core = &self.core;
        let (per_group, top_mcs) = match family {
            ModulationClass::Ht => (8, 7),
            ModulationClass::Vht => (10, 9),
            _ => (12, 11),
        };
        let widths: &[u16] = if family == ModulationClass::Ht { &[20, 40] } else { &[20, 40, 80, 160] };
        let gis: &[u16] = match family {
            // ns-3's HeConfiguration: a 3.2 µs guard interval, the only HE groups.
            ModulationClass::He => &[super::manager::HE_GUARD_INTERVAL_NS],
            _ if core.gi_ns == 400 => &[800, 400],
            _ => &[800],
        };
        let streams = core.max_streams.clamp(1, 4);
        let prefix = match family {
            ModulationClass::Ht => "HtMcs",
            ModulationClass::Vht => "VhtMcs",
            _ => "HeMcs",
        };
        let mut groups = Vec::new();
        for &width_mhz in widths.iter().filter(|&&w| w <= core.width_mhz.max(20)) {
            for &gi_ns in gis {
                for s in 1..=streams {
                    let rates = (0..per_group)
                        .map(|i| {
                            if i > top_mcs {
                                return None;
                            }
                            let mcs = if family == ModulationClass::Ht { 8 * (s - 1) + i } else { i };
                            let mode: WifiMode = format!("{prefix}{mcs}").parse().ok()?;
                            let tx = group_vector(mode, s, gi_ns, width_mhz);
                            Some((mode, first_mpdu_time(&tx, self.settings.packet_length)?))
                        })
                        .collect();
                    groups.push(Group { class: family, streams: s, gi_ns, width_mhz, rates });
                }
            }
        }
        self.groups = groups;
        self.per_group = usize::from(per_group);
    }

    fn airtime(&self, i: usize) -> f64 {
        self.groups[i / self.per_group].rates[i % self.per_group].map_or(f64::INFINITY, |(_, t)| t)
    }

    /// ns-3's lowest index: the first rate of the first group (MCS 0, 20 MHz, one stream).
    fn lowest(&self) -> usize {
        (0..self.groups.len() * self.per_group).find(|&i| self.supported(i)).unwrap_or(0)
    }

    fn supported(&self, i: usize) -> bool {
        self.groups[i / self.per_group].rates[i % self.per_group].is_some()
    }

    /// The TX vector of rate `i`.
    fn vector_of(&self, i: usize) -> TxVector {
        let g = &self.groups[i / self.per_group];
        match g.rates[i % self.per_group] {
            Some((mode, _)) => group_vector(mode, g.streams, g.gi_ns, g.width_mhz),
            None => self.core.vector(self.core.default_mode()),
        }
    }

    /// SIFS, slot and ns-3's block-ACK time (68 µs) of this PHY, in seconds.
    fn phy_timing(&self) -> (f64, f64, f64) {
        let band = self.core.standard.map_or(WifiPhyBand::Band5GHz, |s| s.band());
        // An ERP BSS works with the short slot (ns-3 switches to it on association).
        let (sifs, slot) = if band == WifiPhyBand::Band2_4GHz { (10e-6, 9e-6) } else { (16e-6, 9e-6) };
        (sifs, slot, 68e-6)
    }

    /// ns-3's `CalculateRetransmits`: the attempts of rate `i` that fit in 6 ms with their
    /// backoff (1 until it has succeeded once, then 2 to 7).
    fn retransmits(&self, r: &RateStats, i: usize) -> u32 {
        if r.ewma < 1.0 {
            return 1;
        }
        let (sifs, slot, block_ack) = self.phy_timing();
        let (data, ack) = (self.airtime(i), sifs + block_ack);
        let mut t = 23.0 * slot + 2.0 * (data + ack);
        let mut count = 2;
        for c in [33.0, 67.0, 135.0, 271.0, 511.0] {
            t += c * slot + ack + data;
            if t >= SEGMENT || count == 7 {
                break;
            }
            count += 1;
        }
        count
    }

    /// The station of `peer`, created (groups, sampling table, statistics) on first use.
    fn station(&mut self, now: Time, peer: Mac48Address) -> Option<usize> {
        if let Some(i) = self.stations.iter().position(|s| s.address == peer) {
            return Some(i);
        }
        let family = family(&self.core)?;
        if self.groups.is_empty() {
            self.build_groups(family);
        }
        let r = self.per_group;
        let columns = self.settings.sample_columns.max(1) as usize;
        let mut table = vec![vec![0usize; r]; columns];
        for column in &mut table {
            for i in 0..r {
                // ns-3 draws an integer in [0, R], R included.
                let u = self.settings.sampler.as_mut().map_or(0.0, RandomVariable::value);
                let mut pos = (i + ((u * (r + 1) as f64) as usize).min(r)) % r;
                while column[pos] != 0 {
                    pos = (pos + 1) % r;
                }
                column[pos] = i;
            }
        }
        let n = self.groups.len();
        let rates = (0..n * r)
            .map(|i| RateStats { retry_count: u32::from(self.supported(i)), ..RateStats::default() })
            .collect();
        let lowest = self.lowest();
        // The sampling rotation starts after group 0 of ns-3's numbering (our first group
        // when it is HT 20 MHz, long GI, one stream; before it otherwise).
        let first_is_zero = self.groups.first().is_some_and(|g| g.class == ModulationClass::Ht);
        let mut s = Station {
            address: peer,
            next_stats_update: now,
            txrate: lowest,
            max_tp: lowest,
            max_tp2: lowest,
            max_prob: lowest,
            total_packets: 0,
            sample_packets: 0,
            is_sampling: false,
            long_retry: 0,
            sample_group: if first_is_zero { 0 } else { n - 1 },
            sample_wait: 0,
            sample_tries: 4,
            sample_count: 16,
            samples_slow: 0,
            cursors: vec![(0, 0); n],
            rates,
            sample_table: table,
        };
        self.advance_sample(&mut s);
        self.update_stats(now, &mut s);
        s.txrate = self.find_rate(&mut s);
        self.stations.push(s);
        Some(self.stations.len() - 1)
    }

    /// Moves the rotation to the next group and that group's cursor to its next entry.
    fn advance_sample(&self, s: &mut Station) {
        s.sample_group = (s.sample_group + 1) % self.groups.len();
        let (row, col) = &mut s.cursors[s.sample_group];
        *row += 1;
        if *row == self.per_group {
            *row = 0;
            *col = (*col + 1) % self.settings.sample_columns.max(1) as usize;
        }
    }

    /// The next candidate for sampling (ns-3 `GetNextSample`).
    fn next_sample(&self, s: &mut Station) -> usize {
        let g = s.sample_group;
        let (row, col) = s.cursors[g];
        let candidate = g * self.per_group + s.sample_table[col][row];
        self.advance_sample(s);
        candidate
    }

    /// Folds the interval into the averages and ranks the rates (ns-3 `UpdateStats`).
    fn update_stats(&self, now: Time, s: &mut Station) {
        let lowest = self.lowest();
        s.next_stats_update = now + self.settings.update_interval;
        s.samples_slow = 0;
        s.sample_count = 8 * self.groups.len() as u32;
        (s.max_tp, s.max_tp2, s.max_prob) = (lowest, lowest, lowest);
        let weight = f64::from(self.settings.ewma_level);
        for i in 0..s.rates.len() {
            if !self.supported(i) {
                continue;
            }
            let r = &mut s.rates[i];
            r.retry_updated = false;
            if let Some(p) = (100 * r.successes).checked_div(r.attempts) {
                let p = f64::from(p);
                r.samples_skipped = 0;
                r.ewma =
                    if r.success_hist == 0 { p } else { (p * (100.0 - weight) + r.ewma * weight) / 100.0 };
                r.throughput = throughput(r.ewma, self.airtime(i));
                r.success_hist += u64::from(r.successes);
            } else {
                r.samples_skipped += 1;
            }
            (r.attempts, r.successes) = (0, 0);
            if s.rates[i].throughput != 0.0 {
                rank(s, i);
            }
        }
        for i in [s.max_tp, s.max_tp2, s.max_prob] {
            if !s.rates[i].retry_updated {
                let count = self.retransmits(&s.rates[i], i);
                (s.rates[i].retry_count, s.rates[i].retry_updated) = (count, true);
            }
        }
    }

    /// The rate of the next frame's first attempt (ns-3 `FindRate`).
    fn find_rate(&self, s: &mut Station) -> usize {
        if s.sample_packets + s.total_packets == 0 {
            return s.max_tp;
        }
        if s.sample_wait == 0 && s.sample_tries != 0 {
            let c = self.next_sample(s);
            let r = s.rates[c];
            let chosen = [s.max_tp, s.max_tp2, s.max_prob].contains(&c);
            if self.supported(c) && !chosen && r.ewma <= 95.0 {
                let group = |i: usize| &self.groups[i / self.per_group];
                let faster = self.airtime(c) < self.airtime(s.max_tp2)
                    || (group(c).streams < group(s.max_tp).streams
                        && self.airtime(c) < self.airtime(s.max_prob));
                let sample = faster || {
                    s.samples_slow += 1;
                    r.samples_skipped >= 20 && s.samples_slow <= 2
                };
                if sample {
                    s.is_sampling = true;
                    s.sample_tries -= 1;
                    return c;
                }
            }
        }
        s.sample_wait = s.sample_wait.saturating_sub(1);
        s.max_tp
    }

    /// A frame's outcome is known: packet counters, statistics when due, the next first rate.
    fn frame_done(&mut self, now: Time, i: usize) {
        let mut s = std::mem::take(&mut self.stations[i]);
        s.total_packets += 1;
        if s.is_sampling {
            s.sample_packets += 1;
        }
        if s.sample_wait == 0 && s.sample_tries == 0 && s.sample_count > 0 {
            // ns-3: 16 frames plus two per MPDU of an average A-MPDU (one here).
            (s.sample_wait, s.sample_tries) = (18, 1);
            s.sample_count -= 1;
        }
        (s.is_sampling, s.long_retry) = (false, 0);
        if now >= s.next_stats_update {
            self.update_stats(now, &mut s);
        }
        s.txrate = self.find_rate(&mut s);
        self.stations[i] = s;
    }

    /// The chain's stages: (rate, attempts).
    fn chain(s: &Station) -> [(usize, u32); 3] {
        let a = |i: usize| s.rates[i].retry_count;
        if s.is_sampling {
            [(s.txrate, 1), (s.max_tp2, a(s.max_tp2)), (s.max_prob, a(s.max_prob))]
        } else {
            [(s.max_tp, a(s.max_tp)), (s.max_tp2, a(s.max_tp2)), (s.max_prob, a(s.max_prob))]
        }
    }

    fn count_retries(s: &Station) -> u32 {
        Self::chain(s).iter().map(|(_, a)| a).sum()
    }

    /// The legacy Minstrel of a non-HT device, made on first use with this manager's settings.
    fn legacy(&mut self) -> &mut MinstrelWifiManager {
        if self.legacy.is_none() {
            let settings =
                MinstrelSettings { update_interval: self.legacy_update_interval, ..self.settings.clone() };
            self.legacy = Some(Box::new(MinstrelWifiManager::with_settings(self.core.clone(), settings)));
        }
        self.legacy.as_mut().expect("made above")
    }

    fn is_legacy(&self) -> bool {
        family(&self.core).is_none()
    }

    /// The data rate (bit/s) of the rate MinstrelHt ranks best towards `peer`.
    pub fn best_rate(&self, peer: Mac48Address) -> Option<u64> {
        let s = self.stations.iter().find(|s| s.address == peer)?;
        self.vector_of(s.max_tp).data_rate()
    }
}

/// ns-3's throughput of a rate: the success average (capped at 90, nothing under 10) per second
/// of airtime.
fn throughput(ewma: f64, airtime: f64) -> f64 {
    if ewma < 10.0 {
        0.0
    } else {
        ewma.min(90.0) / airtime
    }
}

/// Rate `i` competes for the best, second best and most reliable places (ns-3
/// `SetBestStationThRates`, `SetBestProbabilityRate`: strict comparisons, earlier rates win
/// ties).
fn rank(s: &mut Station, i: usize) {
    let (tp, p) = (s.rates[i].throughput, s.rates[i].ewma);
    let beats = |j: usize| tp > s.rates[j].throughput || (tp == s.rates[j].throughput && p > s.rates[j].ewma);
    if beats(s.max_tp) {
        (s.max_tp2, s.max_tp) = (s.max_tp, i);
    } else if beats(s.max_tp2) {
        s.max_tp2 = i;
    }
    let best = s.rates[s.max_prob];
    if (p > 75.0 && tp > best.throughput) || (p <= 75.0 && p > best.ewma) {
        s.max_prob = i;
    }
}

/// The vector of `mode` in a group of `streams`, `gi_ns` and `width_mhz`.
fn group_vector(mode: WifiMode, streams: u8, gi_ns: u16, width_mhz: u16) -> TxVector {
    let mut tx = TxVector::new(mode, width_mhz);
    (tx.nss, tx.gi_ns) = (streams, gi_ns);
    tx
}

impl WifiRemoteStationManager for MinstrelHtWifiManager {
    fn core(&self) -> &ManagerCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut ManagerCore {
        &mut self.core
    }
    fn data_vector(&mut self, now: Time, peer: Mac48Address) -> TxVector {
        if self.is_legacy() {
            return self.legacy().data_vector(now, peer);
        }
        let Some(i) = self.station(now, peer) else { return self.core.vector(self.core.default_mode()) };
        let s = &self.stations[i];
        let tx = self.vector_of(s.txrate);
        let rate = tx.data_rate().unwrap_or(0);
        if !s.is_sampling && rate != self.last_rate {
            let old = self.last_rate;
            self.last_rate = rate;
            self.rate.fire(now, &(old, rate));
        }
        tx
    }
    /// The fastest basic non-HT mode not above the reference rate of the current MCS (6 to
    /// 54 Mb/s for MCS 0 to 7 and above), as ns-3's.
    fn rts_vector(&mut self, peer: Mac48Address) -> TxVector {
        if self.is_legacy() {
            return self.legacy().rts_vector(peer);
        }
        let reference = self.stations.iter().find(|s| s.address == peer).map_or(6_000_000, |s| {
            let mcs = self.vector_of(s.txrate).mode.mcs().unwrap_or(0) % 8;
            [6, 12, 18, 24, 36, 48, 54, 54][usize::from(mcs)] * 1_000_000
        });
        let standard = self.core.standard;
        let rate = |m: &WifiMode| TxVector::new(*m, 20).data_rate().unwrap_or(0);
        let mode = standard
            .and_then(|st| {
                non_ht_modes(&st).filter(|m| m.is_bss_basic() && rate(m) <= reference).max_by_key(rate)
            })
            .unwrap_or_else(|| self.core.default_mode());
        self.core.vector(mode)
    }
    fn report_data_ok(&mut self, now: Time, peer: Mac48Address, ack_snr: f64, data_snr: f64, tx: &TxVector) {
        if self.is_legacy() {
            return self.legacy().report_data_ok(now, peer, ack_snr, data_snr, tx);
        }
        // As ns-3, every acknowledged frame counts at the current rate, management frames
        // too (the first, an association frame, starts the station).
        let Some(i) = self.station(now, peer) else { return };
        let s = &mut self.stations[i];
        let r = s.txrate;
        s.rates[r].successes += 1;
        s.rates[r].attempts += 1;
        self.frame_done(now, i);
    }
    fn report_data_failed(&mut self, peer: Mac48Address) {
        if self.is_legacy() {
            return self.legacy().report_data_failed(peer);
        }
        let Some(s) = self.stations.iter_mut().find(|s| s.address == peer) else { return };
        if s.long_retry >= Self::count_retries(s) {
            return;
        }
        let r = s.txrate;
        s.rates[r].attempts += 1;
        s.long_retry += 1;
        // The next attempt's rate: the chain's stage for this many failures.
        let [(_, a), (r2, b), (r3, _)] = Self::chain(s);
        s.txrate = if s.long_retry < a {
            s.txrate
        } else if s.long_retry < a + b {
            r2
        } else {
            r3
        };
    }
    fn report_final_data_failed(&mut self, now: Time, peer: Mac48Address) {
        if self.is_legacy() {
            return self.legacy().report_final_data_failed(now, peer);
        }
        if let Some(i) = self.stations.iter().position(|s| s.address == peer) {
            self.frame_done(now, i);
        }
    }
    fn report_rts_failed(&mut self, peer: Mac48Address) {
        if self.is_legacy() {
            self.legacy().report_rts_failed(peer);
        }
    }
    fn need_retransmission(&mut self, peer: Mac48Address, normally: bool) -> bool {
        if self.is_legacy() {
            return self.legacy().need_retransmission(peer, normally);
        }
        match self.stations.iter().find(|s| s.address == peer) {
            Some(s) => s.long_retry < Self::count_retries(s),
            None => normally,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wifi::standard::WifiPhyStandard;

    fn manager(standard: &str, width_mhz: u16) -> MinstrelHtWifiManager {
        let mut m = MinstrelHtWifiManager::default();
        m.core.standard = Some(standard.parse::<WifiPhyStandard>().unwrap());
        m.core.width_mhz = width_mhz;
        let stream = iodsim_core::random::RngStream::new(1, 7, 1);
        let dist = iodsim_core::random::Distribution::Uniform { min: 0.0, max: 1.0 };
        m.settings.sampler = Some(RandomVariable::new(dist, stream, false));
        m
    }

    fn micros(t: f64) -> f64 {
        (t * 1e9).round() / 1e3
    }

    /// ns-3's estimates for a 1200-byte MPDU opening an A-MPDU (worked out from its rules:
    /// 1516.307 µs at HtMcs0, 184.030 at HtMcs7 on 20 MHz; 60.671 at VhtMcs9 on 80 MHz; 1359.829
    /// at HeMcs0 on 20 MHz and 62.851 at HeMcs11 on 80 MHz, 3.2 µs guard interval) and the
    /// attempts that fit in 6 ms once a rate has succeeded (HT 20 MHz at 5 GHz: 3, 4, then 5).
    #[test]
    fn rates_have_ns3s_airtimes_and_attempts() {
        let mut n = manager("802.11n-5GHz", 20);
        n.build_groups(ModulationClass::Ht);
        assert_eq!(n.groups.len(), 1);
        assert_eq!((micros(n.airtime(0)), micros(n.airtime(7))), (1516.307, 184.03));
        let seen = RateStats { ewma: 100.0, ..RateStats::default() };
        let counts: Vec<u32> = (0..8).map(|i| n.retransmits(&seen, i)).collect();
        assert_eq!(counts, [3, 4, 5, 5, 5, 5, 5, 5]);
        assert_eq!(n.retransmits(&RateStats::default(), 0), 1, "never succeeded: one attempt");
        let mut ac = manager("802.11ac", 80);
        ac.build_groups(ModulationClass::Vht);
        let widths: Vec<u16> = ac.groups.iter().map(|g| g.width_mhz).collect();
        assert_eq!(widths, [20, 40, 80]);
        assert!(ac.groups[0].rates[9].is_none(), "VhtMcs9 does not exist on 20 MHz with one stream");
        assert_eq!(micros(ac.airtime(2 * 10 + 9)), 60.671);
        let mut ax = manager("802.11ax-5GHz", 80);
        ax.build_groups(ModulationClass::He);
        assert_eq!((micros(ax.airtime(0)), micros(ax.airtime(2 * 12 + 11))), (1359.829, 62.851));
        assert!(ax.groups.iter().all(|g| g.gi_ns == 3200));
    }

    /// A station starts at MCS 0 of 20 MHz, samples four rates in a row (each tried once, then
    /// the chain goes on at the second best), settles on the fastest rate of the widest group on
    /// a clean link, and a failing frame walks best, second best, most reliable and is dropped
    /// when the chain is used up.
    #[test]
    fn a_clean_link_settles_on_the_fastest_rate_and_failures_walk_the_chain() {
        let mut m = manager("802.11ac", 80);
        let peer = Mac48Address::from_u64(2);
        let first = m.data_vector(Time::ZERO, peer);
        assert_eq!((first.mode.name(), first.width_mhz), ("VhtMcs0", 20));
        let mut now = Time::ZERO;
        let mut sampled = Vec::new();
        for k in 0..3000 {
            now += Time::from_micros(200);
            let tx = m.data_vector(now, peer);
            if k < 40 {
                sampled.push(m.stations[0].is_sampling);
            }
            m.report_data_ok(now, peer, 100.0, 100.0, &tx);
        }
        // Four samples as soon as the table offers candidates (a candidate that is one of the
        // chosen rates or does not exist is passed over), then 18 frames at the best rate.
        let fourth = sampled.iter().enumerate().filter(|(_, s)| **s).nth(3).map(|(k, _)| k);
        assert!(fourth.is_some_and(|k| k < 12), "{sampled:?}");
        let after = &sampled[fourth.unwrap() + 1..];
        assert!(after[..18].iter().all(|s| !s) && after[18..].iter().any(|s| *s), "{sampled:?}");
        let s = &m.stations[0];
        for column in &s.sample_table {
            let mut c = column.clone();
            c.sort();
            assert_eq!(c, (0..10).collect::<Vec<_>>(), "each column a permutation of the rate ids");
        }
        let best = m.vector_of(s.max_tp);
        assert_eq!((best.mode.name(), best.width_mhz), ("VhtMcs9", 80));
        let (a, b, c) =
            (s.rates[s.max_tp].retry_count, s.rates[s.max_tp2].retry_count, s.rates[s.max_prob].retry_count);
        assert!(a >= 2 && b >= 2 && c >= 2, "rates that succeeded get 2 to 7 attempts");
        // Wait out the sampling of the next frame, then fail one frame to the end.
        while m.stations[0].is_sampling || m.stations[0].sample_wait == 0 {
            now += Time::from_micros(200);
            let tx = m.data_vector(now, peer);
            m.report_data_ok(now, peer, 100.0, 100.0, &tx);
        }
        let s = m.stations[0].clone();
        let mut used = vec![m.stations[0].txrate];
        while m.need_retransmission(peer, true) {
            m.report_data_failed(peer);
            if !m.need_retransmission(peer, true) {
                break;
            }
            used.push(m.stations[0].txrate);
        }
        let expected: Vec<usize> = [(s.max_tp, a), (s.max_tp2, b), (s.max_prob, c)]
            .iter()
            .flat_map(|&(r, n)| std::iter::repeat_n(r, n as usize))
            .collect();
        assert_eq!(used, expected);
        m.report_final_data_failed(now, peer);
        assert_eq!(m.stations[0].long_retry, 0);
    }

    /// Ranking: the throughput (success average capped at 90, none under 10, over the airtime)
    /// orders the best two, and the most reliable is the fastest over 75 % (else the most
    /// successful).
    #[test]
    fn rates_rank_by_capped_throughput() {
        assert_eq!(throughput(9.9, 1e-4), 0.0);
        assert_eq!(throughput(95.0, 1e-4), throughput(90.0, 1e-4));
        let mut m = manager("802.11n-5GHz", 20);
        let peer = Mac48Address::from_u64(3);
        m.data_vector(Time::ZERO, peer);
        let mut s = m.stations[0].clone();
        for (i, ewma) in [(0, 100.0), (3, 100.0), (5, 80.0), (7, 40.0)] {
            s.rates[i].ewma = ewma;
            s.rates[i].throughput = throughput(ewma, m.airtime(i));
        }
        (s.max_tp, s.max_tp2, s.max_prob) = (0, 0, 0);
        for i in [0, 3, 5, 7] {
            rank(&mut s, i);
        }
        // MCS 5 at 80 % beats MCS 3 at 90 (capped): 80/221 µs > 90/406 µs; MCS 7 at 40 % is
        // 40/184 < 90/406.
        assert_eq!((s.max_tp, s.max_tp2, s.max_prob), (5, 3, 5));
    }
}
