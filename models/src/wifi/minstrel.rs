//! `ns3::MinstrelWifiManager`: rate control by measured delivery (the Linux/madwifi Minstrel
//! algorithm, for non-HT modes), as ns-3 implements it.
//!
//! Per peer, the modes are indexed as the peer's supported rates are (the PHY's default mode
//! first, then the others in the PHY's order: for 802.11g 1, 2, 5.5, 11, 6, ... 54 Mb/s). For
//! each mode Minstrel keeps the attempts and successes of data frames; every `UpdateStatistics`
//! (checked when a frame's outcome is known) it folds the interval's success ratio into an
//! exponentially weighted average (`EWMA` % weight for the past, in ns-3's integer scale where
//! 18000 is certainty) and ranks the modes by expected throughput: the average times the
//! frames per second of a `PacketLength`-byte frame at that mode. It keeps the best, the second
//! best and the most reliable mode.
//!
//! Each frame goes through a **retry chain** of four stages: the best mode, the second best, the
//! most reliable, the lowest; each stage is given the number of attempts that fit in 6 ms at its
//! mode (2 to 10; 2 for modes under 10 % or over 95 % success), and the frame is dropped when
//! the chain is used up (Minstrel's limit replaces `MaxSsrc`/`MaxSlrc`).
//!
//! **Sampling** (`LookAroundRate` % of the frames): the next mode of a sampling table (random
//! permutations of the modes, `SampleColumn` columns, drawn when the peer's rates are known) is
//! tried first; a mode slower than the best one is tried in the chain's second stage instead
//! (unless it went unsampled for 20 intervals), so that sampling a slow mode costs little.
//!
//! ns-3 refuses this manager on HT, VHT and HE devices (its `MinstrelHtWifiManager` handles
//! those); installing it on one is an error here too.

use super::manager::{ManagerCore, WifiRemoteStationManager};
use super::mode::{non_ht_modes, ModulationClass, WifiMode};
use super::standard::WifiStandard;
use super::timing::{ppdu_duration, MacTiming, TxVector};
use crate::network::Mac48Address;
use iodsim_core::random::RandomVariable;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, AttrKind, Object, ObjectType, Time, TracedCallback, Unit};

/// Certainty in Minstrel's integer probability scale.
const CERTAIN: u32 = 18_000;

/// What Minstrel knows of one mode towards one peer (ns-3 `RateInfo`).
#[derive(Clone, Copy, Debug, Default)]
struct RateInfo {
    /// Airtime of a `PacketLength`-byte frame at this mode.
    perfect_tx_time: Time,
    retry_count: u32,
    adjusted_retry_count: u32,
    attempts: u32,
    successes: u32,
    /// Success probability of the last interval and its average (0..=18000).
    prob: u32,
    ewma: u32,
    throughput: u32,
    success_hist: u64,
    attempt_hist: u64,
    samples_skipped: u8,
    /// Samples left (-1: no limit).
    sample_limit: i32,
}

/// One peer (ns-3 `MinstrelWifiRemoteStation`).
#[derive(Clone, Debug, Default)]
struct Station {
    address: Mac48Address,
    next_stats_update: Time,
    col: usize,
    index: usize,
    max_tp: usize,
    max_tp2: usize,
    max_prob: usize,
    total_packets: i64,
    sample_packets: i64,
    samples_deferred: i64,
    is_sampling: bool,
    sample_rate: usize,
    sample_deferred: bool,
    short_retry: u32,
    long_retry: u32,
    txrate: usize,
    rates: Vec<RateInfo>,
    /// The sampling table, by column: `sample_table[column][row]`.
    sample_table: Vec<Vec<usize>>,
}

/// What Minstrel and MinstrelHt share: their statistics and sampling settings.
#[derive(Clone, Debug)]
pub(super) struct MinstrelSettings {
    /// How often the averages are updated (`UpdateStatistics`).
    pub update_interval: Time,
    pub look_around_rate: u32,
    pub ewma_level: u32,
    pub sample_columns: u32,
    pub packet_length: u32,
    pub sampler: Option<RandomVariable>,
}

impl Default for MinstrelSettings {
    fn default() -> Self {
        MinstrelSettings {
            update_interval: Time::from_millis(100),
            look_around_rate: 10,
            ewma_level: 75,
            sample_columns: 10,
            packet_length: 1200,
            sampler: None,
        }
    }
}

/// A manager with [`MinstrelSettings`].
pub(super) trait HasMinstrelSettings {
    fn settings(&self) -> &MinstrelSettings;
    fn settings_mut(&mut self) -> &mut MinstrelSettings;
}

/// The attributes of [`MinstrelSettings`] but `UpdateStatistics` (whose default differs):
/// `LookAroundRate`, `EWMA`, `SampleColumn`, `PacketLength`, `SampleVariable`.
pub(super) fn describe_settings<T: ObjectType + HasMinstrelSettings>(t: TypeBuilder<T>) -> TypeBuilder<T> {
    let percent = || AttrKind::uint32(Unit::Dimensionless).max(100.0);
    t.attr(
        "LookAroundRate",
        "Percentage of frames that sample another mode (non-HT Minstrel; MinstrelHt samples by its own rule).",
        percent(),
        10u32,
        |m| m.settings().look_around_rate,
        |m, v| m.settings_mut().look_around_rate = v,
    )
    .attr(
        "EWMA",
        "Weight (%) of the past in the success averages.",
        percent(),
        75u32,
        |m| m.settings().ewma_level,
        |m, v| m.settings_mut().ewma_level = v,
    )
    .attr(
        "SampleColumn",
        "Columns of the sampling table.",
        AttrKind::uint32(Unit::Dimensionless).min(1.0),
        10u32,
        |m| m.settings().sample_columns,
        |m, v| m.settings_mut().sample_columns = v,
    )
    .attr(
        "PacketLength",
        "Frame length whose airtime ranks the modes by throughput.",
        AttrKind::uint32(Unit::Byte).min(1.0),
        1200u32,
        |m| m.settings().packet_length,
        |m, v| m.settings_mut().packet_length = v,
    )
    .attr_text(
        "SampleVariable",
        "Draws the sampling table (uniform in [0, 1), scaled to the modes).",
        AttrKind::Random,
        "ns3::UniformRandomVariable[Min=0.0|Max=1.0]",
        |m| m.settings().sampler.clone().expect("set at construction"),
        |m, v| m.settings_mut().sampler = Some(v),
    )
}

/// `ns3::MinstrelWifiManager`.
#[derive(Debug, Default)]
pub struct MinstrelWifiManager {
    core: ManagerCore,
    settings: MinstrelSettings,
    stations: Vec<Station>,
    rate: TracedCallback<(u64, u64)>,
    last_rate: u64,
}

impl HasMinstrelSettings for MinstrelWifiManager {
    fn settings(&self) -> &MinstrelSettings {
        &self.settings
    }
    fn settings_mut(&mut self) -> &mut MinstrelSettings {
        &mut self.settings
    }
}

impl Object for MinstrelWifiManager {}

impl ObjectType for MinstrelWifiManager {
    const NAME: &'static str = "ns3::MinstrelWifiManager";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        let t = t.help("Chooses the mode with the best measured throughput through a four-stage retry chain, sampling the others now and then (Minstrel, non-HT).")
            .group("Wifi")
            .parent::<dyn WifiRemoteStationManager>()
            .implements::<dyn WifiRemoteStationManager>(|m| m, |m| m)
            .attr_text(
                "UpdateStatistics",
                "How often the success averages are updated.",
                AttrKind::time().min(1e-6),
                "100ms",
                |m| m.settings.update_interval,
                |m, v| m.settings.update_interval = v,
            );
        describe_settings(t).trace("Rate", "The data rate changed (old, new, in bit/s).", |m| &mut m.rate)
    }
}
register_type!(MinstrelWifiManager);

impl MinstrelWifiManager {
    /// A Minstrel with these settings (MinstrelHt's, for a non-HT device).
    pub(super) fn with_settings(core: ManagerCore, settings: MinstrelSettings) -> MinstrelWifiManager {
        MinstrelWifiManager { core, settings, ..MinstrelWifiManager::default() }
    }

    /// The peer's modes, by Minstrel's index: the default mode first, then the others.
    fn modes(&self) -> Vec<WifiMode> {
        let Some(standard) = self.core.standard else { return vec![self.core.default_mode()] };
        let default = self.core.default_mode();
        std::iter::once(default).chain(non_ht_modes(&standard).filter(|m| *m != default)).collect()
    }

    /// The vector of mode index `i`: 20 MHz (22 for DSSS), long preamble.
    fn vector(&self, mode: WifiMode) -> TxVector {
        TxVector::new(mode, 20)
    }

    /// ns-3's estimate of the time a frame of airtime `t` takes with `retries` retransmissions
    /// (`CalculateTimeUnicastPacket`: each attempt with SIFS and an ACK, and half the window,
    /// from 31 slots up, before each retry).
    fn unicast_time(&self, t: Time, retries: u32) -> Time {
        let (sifs, slot, ack) = self.phy_timing();
        let mut tt = t + sifs + ack;
        let mut cw: u32 = 31;
        for _ in 0..retries {
            tt += t + sifs + ack;
            tt += Time::from_secs_f64(f64::from(cw) / 2.0 * slot.as_secs_f64());
            cw = (2 * (cw + 1)).min(1023);
        }
        tt
    }

    /// SIFS, slot and the PHY's ACK time of ns-3 (44 µs for OFDM at 5 GHz, 304 µs at 2.4 GHz).
    fn phy_timing(&self) -> (Time, Time, Time) {
        let Some(standard) = self.core.standard else {
            return (Time::from_micros(16), Time::from_micros(9), Time::from_micros(44));
        };
        let timing = MacTiming::of(standard.standard(), standard.band());
        let dsss_band =
            non_ht_modes(&standard).next().is_some_and(|m| m.modulation_class() == ModulationClass::Dsss);
        let ack = Time::from_micros(if dsss_band { 304 } else { 44 });
        // An ERP BSS works with the short slot (ns-3 switches to it on association).
        let slot = if dsss_band && standard.standard() != WifiStandard::B {
            Time::from_micros(9)
        } else {
            timing.slot
        };
        (timing.sifs, slot, ack)
    }

    /// The station of `peer`, created (with its rate table and sampling table) on first use.
    fn station(&mut self, now: Time, peer: Mac48Address) -> usize {
        if let Some(i) = self.stations.iter().position(|s| s.address == peer) {
            return i;
        }
        let modes = self.modes();
        let band = self.core.standard.map_or(super::standard::WifiPhyBand::Band5GHz, |s| s.band());
        let mut rates: Vec<RateInfo> = modes
            .iter()
            .map(|&m| {
                let t = ppdu_duration(self.settings.packet_length as usize, &self.vector(m), band)
                    .unwrap_or(Time::ZERO);
                RateInfo {
                    perfect_tx_time: t,
                    retry_count: 1,
                    adjusted_retry_count: 1,
                    ..RateInfo::default()
                }
            })
            .collect();
        for r in &mut rates {
            for retries in 2..=10 {
                if self.unicast_time(r.perfect_tx_time, retries) > Time::from_millis(6) {
                    break;
                }
                (r.retry_count, r.adjusted_retry_count, r.sample_limit) = (retries, retries, -1);
            }
        }
        let n = modes.len();
        let columns = self.settings.sample_columns.max(1) as usize;
        let mut table = vec![vec![0usize; n]; columns];
        for column in &mut table {
            for i in 0..n {
                // ns-3 draws an integer in [0, n], n included.
                let u = self.settings.sampler.as_mut().map_or(0.0, RandomVariable::value);
                let uv = ((u * (n + 1) as f64) as usize).min(n);
                let mut pos = (i + uv) % n;
                while column[pos] != 0 {
                    pos = (pos + 1) % n;
                }
                column[pos] = i;
            }
        }
        self.stations.push(Station {
            address: peer,
            next_stats_update: now + self.settings.update_interval,
            col: 0,
            index: 0,
            max_tp: 0,
            max_tp2: 0,
            max_prob: 0,
            total_packets: 0,
            sample_packets: 0,
            samples_deferred: 0,
            is_sampling: false,
            sample_rate: 0,
            sample_deferred: false,
            short_retry: 0,
            long_retry: 0,
            txrate: 0,
            rates,
            sample_table: table,
        });
        self.stations.len() - 1
    }

    /// The attempts of the chain's four stages.
    fn chain(s: &Station) -> [(usize, u32); 4] {
        let a = |i: usize| s.rates[i].adjusted_retry_count;
        let stages = match (s.is_sampling, s.sample_deferred) {
            (false, _) => [s.max_tp, s.max_tp2, s.max_prob, 0],
            (true, true) => [s.max_tp, s.sample_rate, s.max_prob, 0],
            (true, false) => [s.sample_rate, s.max_tp, s.max_prob, 0],
        };
        stages.map(|i| (i, a(i)))
    }

    /// The mode of the next attempt after `long_retry` failures (ns-3 `UpdateRate`: a strict
    /// bound on the first stage, inclusive ones after).
    fn chain_rate(s: &Station) -> usize {
        let [(r1, a1), (r2, a2), (r3, a3), _] = Self::chain(s);
        let l = s.long_retry;
        if l < a1 {
            r1
        } else if l <= a1 + a2 {
            r2
        } else if l <= a1 + a2 + a3 {
            r3
        } else {
            0
        }
    }

    fn next_sample(s: &mut Station) -> usize {
        let n = s.rates.len();
        let value = s.sample_table[s.col][s.index];
        s.index += 1;
        if s.index + 2 > n {
            s.index = 0;
            s.col = (s.col + 1) % s.sample_table.len();
        }
        value
    }

    /// The mode of the next frame's first attempt (ns-3 `FindRate`).
    fn find_rate(&self, s: &mut Station) -> usize {
        if s.total_packets == 0 {
            return 0;
        }
        let delta = s.total_packets * i64::from(self.settings.look_around_rate) / 100
            - (s.sample_packets + s.samples_deferred / 2);
        if delta < 0 {
            return s.max_tp;
        }
        let n = s.rates.len() as i64;
        if delta > 2 * n {
            s.sample_packets += delta - 2 * n;
        }
        let idx = Self::next_sample(s);
        s.sample_rate = idx;
        let rate = s.rates[idx];
        if rate.perfect_tx_time > s.rates[s.max_tp].perfect_tx_time && rate.samples_skipped < 20 {
            // A slower mode is sampled in the chain's second stage.
            s.sample_deferred = true;
            s.samples_deferred += 1;
            s.is_sampling = true;
            return s.max_tp;
        }
        if rate.sample_limit == 0 {
            s.is_sampling = false;
            return s.max_tp;
        }
        s.is_sampling = true;
        if rate.sample_limit > 0 {
            s.rates[idx].sample_limit -= 1;
        }
        idx
    }

    fn update_packet_counters(s: &mut Station) {
        s.total_packets += 1;
        if s.is_sampling && (!s.sample_deferred || s.long_retry >= s.rates[s.max_tp].adjusted_retry_count) {
            s.sample_packets += 1;
        }
        if s.samples_deferred > 0 {
            s.samples_deferred -= 1;
        }
        s.is_sampling = false;
        s.sample_deferred = false;
    }

    /// Folds the interval into the averages and ranks the modes, once per `UpdateStatistics`.
    fn update_stats(&self, now: Time, s: &mut Station) {
        if now < s.next_stats_update {
            return;
        }
        s.next_stats_update = now + self.settings.update_interval;
        for r in &mut s.rates {
            let us = (r.perfect_tx_time.as_nanos() / 1000).max(0) as u32;
            let us = if us == 0 { 1_000_000 } else { us };
            if let Some(p) = (r.successes * CERTAIN).checked_div(r.attempts) {
                r.samples_skipped = 0;
                r.prob = p;
                r.ewma = if r.success_hist == 0 {
                    p
                } else {
                    (p * (100 - self.settings.ewma_level) + r.ewma * self.settings.ewma_level) / 100
                };
                r.throughput = r.ewma * (1_000_000 / us);
            } else {
                r.samples_skipped = r.samples_skipped.saturating_add(1);
            }
            r.success_hist += u64::from(r.successes);
            r.attempt_hist += u64::from(r.attempts);
            (r.successes, r.attempts) = (0, 0);
            if r.ewma > 17_100 || r.ewma < 1_800 {
                if r.retry_count > 2 {
                    r.adjusted_retry_count = 2;
                }
                r.sample_limit = 4;
            } else {
                r.sample_limit = -1;
                r.adjusted_retry_count = r.retry_count;
            }
            if r.adjusted_retry_count == 0 {
                r.adjusted_retry_count = 2;
            }
        }
        let (mut max_tp, mut best) = (0u32, 0usize);
        for (i, r) in s.rates.iter().enumerate() {
            if max_tp < r.throughput {
                (best, max_tp) = (i, r.throughput);
            }
        }
        let (mut max_tp2, mut second) = (0u32, 0usize);
        for (i, r) in s.rates.iter().enumerate() {
            if i != best && max_tp2 < r.throughput {
                (second, max_tp2) = (i, r.throughput);
            }
        }
        let (mut max_prob, mut reliable) = (0u32, 0usize);
        for (i, r) in s.rates.iter().enumerate() {
            // Among the modes over 95 %, the fastest; otherwise the most reliable.
            let reliable_and_faster = r.ewma >= 95 * 180 && r.throughput >= s.rates[reliable].throughput;
            if reliable_and_faster || r.ewma >= max_prob {
                (reliable, max_prob) = (i, r.ewma);
            }
        }
        (s.max_tp, s.max_tp2, s.max_prob) = (best, second, reliable);
        if s.max_tp > s.txrate {
            s.txrate = s.max_tp;
        }
    }

    /// After a frame's outcome: counters, statistics, and the next frame's first mode.
    fn next_frame(&mut self, now: Time, i: usize) {
        let mut s = std::mem::take(&mut self.stations[i]);
        Self::update_packet_counters(&mut s);
        (s.short_retry, s.long_retry) = (0, 0);
        self.update_stats(now, &mut s);
        s.txrate = self.find_rate(&mut s);
        self.stations[i] = s;
    }

    /// The retry limit: the chain's attempts.
    fn count_retries(s: &Station) -> u32 {
        Self::chain(s).iter().map(|(_, a)| a).sum()
    }

    /// The data rate (bit/s) of the mode Minstrel ranks best towards `peer`, once it has a
    /// station for it.
    pub fn best_rate(&self, peer: Mac48Address) -> Option<u64> {
        let s = self.stations.iter().find(|s| s.address == peer)?;
        self.vector(self.mode_at(s.max_tp)).data_rate()
    }

    /// The mode of index `i` for the current standard.
    fn mode_at(&self, i: usize) -> WifiMode {
        self.modes().get(i).copied().unwrap_or_else(|| self.core.default_mode())
    }
}

impl WifiRemoteStationManager for MinstrelWifiManager {
    fn core(&self) -> &ManagerCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut ManagerCore {
        &mut self.core
    }
    fn data_vector(&mut self, now: Time, peer: Mac48Address) -> TxVector {
        let i = self.station(now, peer);
        let mode = self.mode_at(self.stations[i].txrate);
        let tx = self.vector(mode);
        let rate = tx.data_rate().unwrap_or(0);
        if rate != self.last_rate {
            let old = self.last_rate;
            self.last_rate = rate;
            self.rate.fire(now, &(old, rate));
        }
        tx
    }
    fn rts_vector(&mut self, _: Mac48Address) -> TxVector {
        let mode = self.mode_at(0);
        self.vector(mode)
    }
    fn report_data_ok(
        &mut self,
        now: Time,
        peer: Mac48Address,
        _ack_snr: f64,
        _data_snr: f64,
        _tx: &TxVector,
    ) {
        let Some(i) = self.stations.iter().position(|s| s.address == peer) else { return };
        let s = &mut self.stations[i];
        let r = s.txrate;
        s.rates[r].successes += 1;
        s.rates[r].attempts += 1;
        self.next_frame(now, i);
    }
    fn report_data_failed(&mut self, peer: Mac48Address) {
        let Some(i) = self.stations.iter().position(|s| s.address == peer) else { return };
        let s = &mut self.stations[i];
        s.long_retry += 1;
        let r = s.txrate;
        s.rates[r].attempts += 1;
        s.txrate = Self::chain_rate(s);
    }
    fn report_final_data_failed(&mut self, now: Time, peer: Mac48Address) {
        let Some(i) = self.stations.iter().position(|s| s.address == peer) else { return };
        self.next_frame(now, i);
    }
    fn report_rts_failed(&mut self, peer: Mac48Address) {
        if let Some(s) = self.stations.iter_mut().find(|s| s.address == peer) {
            s.short_retry += 1;
        }
    }
    fn need_retransmission(&mut self, peer: Mac48Address, normally: bool) -> bool {
        match self.stations.iter().find(|s| s.address == peer) {
            Some(s) => s.long_retry < Self::count_retries(s),
            None => normally,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wifi::standard::{WifiPhyBand, WifiPhyStandard};

    fn manager(standard: WifiStandard, band: WifiPhyBand) -> MinstrelWifiManager {
        let mut m = MinstrelWifiManager::default();
        m.core.standard = Some(WifiPhyStandard::new(standard, band).unwrap());
        let stream = iodsim_core::random::RngStream::new(1, 7, 1);
        let dist = iodsim_core::random::Distribution::Uniform { min: 0.0, max: 1.0 };
        m.settings.sampler = Some(RandomVariable::new(dist, stream, false));
        m
    }

    /// The attempts that fit in 6 ms (ns-3 `RateInit`): a 1200-byte frame takes 1624 µs at
    /// 6 Mb/s and 200 µs at 54 Mb/s (802.11a); with SIFS, ACK and half the window before each
    /// retry, two attempts fit at 6 Mb/s (5.48 ms; three take 7.75) and four at 54 Mb/s (3.49
    /// ms; five take 6.12).
    #[test]
    fn each_mode_gets_the_attempts_that_fit_in_6_ms() {
        let mut m = manager(WifiStandard::A, WifiPhyBand::Band5GHz);
        let i = m.station(Time::ZERO, Mac48Address::from_u64(1));
        let s = &m.stations[i];
        let modes = m.modes();
        assert_eq!(modes[0], WifiMode::OFDM_6MBPS);
        assert_eq!(s.rates[0].perfect_tx_time, Time::from_micros(1624));
        assert_eq!(s.rates[7].perfect_tx_time, Time::from_micros(200));
        assert_eq!((s.rates[0].retry_count, s.rates[7].retry_count), (2, 4));
        // Every column of the sampling table is a permutation of the modes.
        for column in &s.sample_table {
            let mut c = column.clone();
            c.sort();
            assert_eq!(c, (0..modes.len()).collect::<Vec<_>>());
        }
    }

    /// On a link where every frame gets through, the best mode becomes the fastest, and a
    /// failing frame walks down the chain to the lowest mode.
    #[test]
    fn a_clean_link_settles_on_the_fastest_mode_and_failures_walk_the_chain() {
        let mut m = manager(WifiStandard::A, WifiPhyBand::Band5GHz);
        let peer = Mac48Address::from_u64(2);
        let mut now = Time::ZERO;
        let mut used = Vec::new();
        for _ in 0..2000 {
            now += Time::from_millis(1);
            let tx = m.data_vector(now, peer);
            used.push(tx.mode);
            m.report_data_ok(now, peer, 100.0, 100.0, &tx);
        }
        let last: Vec<_> = used[1500..].to_vec();
        let fastest = last.iter().filter(|x| x.name() == "OfdmRate54Mbps").count();
        // 10 % of frames sample; the others go at 54 Mb/s.
        assert!(fastest as f64 > 0.85 * last.len() as f64, "{fastest} of {}", last.len());
        let s = &m.stations[0];
        assert_eq!(m.modes()[s.max_tp].name(), "OfdmRate54Mbps");
        // A frame that keeps failing goes through best, second best, most reliable, lowest, and
        // is dropped when the chain's attempts are used.
        let limit = MinstrelWifiManager::count_retries(&m.stations[0]);
        let mut attempts = 1;
        while m.need_retransmission(peer, true) {
            m.report_data_failed(peer);
            if !m.need_retransmission(peer, true) {
                break;
            }
            attempts += 1;
        }
        assert!(attempts as u32 <= limit + 1, "{attempts} attempts, chain {limit}");
        assert_eq!(m.stations[0].txrate, 0, "the last stage is the lowest mode");
    }
}
