//! `ns3::MinstrelWifiManager`: rate control by measured delivery (the Linux/madwifi Minstrel
//! algorithm ns-3 implements, for non-HT modes).
//!
//! Per peer and per mode it counts the attempts and successes of data frames; every
//! `UpdateStatistics` it folds the interval's success ratio into an exponentially weighted
//! average (weight `EWMA` % for the past) and ranks the modes by expected throughput (average
//! success × data rate). Each frame is sent at the best mode, except a `LookAroundRate` % share
//! of frames sent at a random other mode, so that the statistics of every mode stay fresh.
//!
//! Simplified against ns-3: a retry goes again through the choice above (ns-3 follows a
//! four-step retry chain: best, second best, highest probability, lowest mode); throughput is
//! ranked by data rate, not by the measured transmission time of an average frame.

use super::manager::{ManagerCore, WifiRemoteStationManager};
use super::mode::non_ht_modes;
use super::timing::TxVector;
use crate::network::Mac48Address;
use iodsim_core::random::RandomVariable;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, AttrKind, Object, ObjectType, Time, TracedCallback, Unit};

/// What Minstrel knows of one mode towards one peer.
#[derive(Clone, Copy, Debug, Default)]
struct RateStats {
    attempts: u32,
    successes: u32,
    /// Average success probability (`None` until the mode has been tried).
    ewma: Option<f64>,
}

#[derive(Clone, Debug)]
struct Peer {
    address: Mac48Address,
    rates: Vec<RateStats>,
    best: usize,
    /// The mode of the frame in flight, whose outcome is reported next.
    pending: Option<usize>,
    last_update: Time,
}

/// `ns3::MinstrelWifiManager`.
#[derive(Debug)]
pub struct MinstrelWifiManager {
    core: ManagerCore,
    update_interval: Time,
    look_around_percent: f64,
    ewma_percent: f64,
    sampler: Option<RandomVariable>,
    modes: Vec<TxVector>,
    peers: Vec<Peer>,
    rate: TracedCallback<(u64, u64)>,
}

impl Default for MinstrelWifiManager {
    fn default() -> Self {
        MinstrelWifiManager {
            core: ManagerCore::default(),
            update_interval: Time::from_millis(100),
            look_around_percent: 10.0,
            ewma_percent: 75.0,
            sampler: None,
            modes: Vec::new(),
            peers: Vec::new(),
            rate: TracedCallback::default(),
        }
    }
}

impl Object for MinstrelWifiManager {}

impl ObjectType for MinstrelWifiManager {
    const NAME: &'static str = "ns3::MinstrelWifiManager";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Chooses the mode with the best measured throughput, sampling the others now and then (Minstrel).")
            .group("Wifi")
            .parent::<dyn WifiRemoteStationManager>()
            .implements::<dyn WifiRemoteStationManager>(|m| m, |m| m)
            .attr_text(
                "UpdateStatistics",
                "How often the success averages are updated.",
                AttrKind::time().min(1e-6),
                "100ms",
                |m| m.update_interval,
                |m, v| m.update_interval = v,
            )
            .attr(
                "LookAroundRate",
                "Percentage of frames sent at a random mode to sample it.",
                AttrKind::double(Unit::Dimensionless).min(0.0).max(100.0),
                10.0,
                |m| m.look_around_percent,
                |m, v| m.look_around_percent = v,
            )
            .attr(
                "EWMA",
                "Weight (%) of the past in the success averages.",
                AttrKind::double(Unit::Dimensionless).min(0.0).max(100.0),
                75.0,
                |m| m.ewma_percent,
                |m, v| m.ewma_percent = v,
            )
            .attr_text(
                "SampleVariable",
                "Draws which frames sample and which mode they sample.",
                AttrKind::Random,
                "ns3::UniformRandomVariable[Min=0.0|Max=1.0]",
                |m| m.sampler.clone().expect("set at construction"),
                |m, v| m.sampler = Some(v),
            )
            .trace("Rate", "The best mode changed (old, new data rate in bit/s).", |m| &mut m.rate)
    }
}
register_type!(MinstrelWifiManager);

impl MinstrelWifiManager {
    /// Counts the attempt of the rate last chosen for `peer`, and its success.
    fn record(&mut self, peer: Mac48Address, ok: bool) {
        if let Some(p) = self.peers.iter_mut().find(|p| p.address == peer) {
            if let Some(k) = p.pending.take() {
                p.rates[k].attempts += 1;
                p.rates[k].successes += u32::from(ok);
            }
        }
    }

    /// The modes it chooses among: the standard's non-HT modes, slowest first.
    fn ensure_modes(&mut self) {
        if !self.modes.is_empty() {
            return;
        }
        let Some(standard) = self.core.standard else { return };
        let mut modes: Vec<TxVector> = non_ht_modes(&standard)
            .map(|m| self.core.vector(m))
            .filter(|v| v.data_rate().is_some())
            .collect();
        modes.sort_by_key(|v| v.data_rate());
        self.modes = modes;
    }

    fn peer_index(&mut self, now: Time, address: Mac48Address) -> usize {
        if let Some(i) = self.peers.iter().position(|p| p.address == address) {
            return i;
        }
        let n = self.modes.len();
        self.peers.push(Peer {
            address,
            rates: vec![RateStats::default(); n],
            best: 0,
            pending: None,
            last_update: now,
        });
        self.peers.len() - 1
    }

    /// Folds the interval's counts into the averages and picks the best mode.
    fn update(&mut self, now: Time, i: usize) {
        let w = self.ewma_percent / 100.0;
        let rate = |k: usize| self.modes.get(k).and_then(TxVector::data_rate).unwrap_or(0);
        let peer = &mut self.peers[i];
        for r in &mut peer.rates {
            if r.attempts > 0 {
                let p = f64::from(r.successes) / f64::from(r.attempts);
                r.ewma = Some(r.ewma.map_or(p, |old| old * w + p * (1.0 - w)));
                (r.attempts, r.successes) = (0, 0);
            }
        }
        // Untried modes count as perfect, so that each gets its chance (as Minstrel starts).
        let throughput = |k: usize| peer.rates[k].ewma.unwrap_or(1.0) * rate(k) as f64;
        let best =
            (0..peer.rates.len()).max_by(|&a, &b| throughput(a).total_cmp(&throughput(b))).unwrap_or(0);
        let (old, new) = (rate(peer.best), rate(best));
        peer.best = best;
        peer.last_update = now;
        if new != old {
            self.rate.fire(now, &(old, new));
        }
    }

    /// The current best mode towards `peer` (for tests and reports).
    pub fn best_rate(&self, peer: Mac48Address) -> Option<u64> {
        let p = self.peers.iter().find(|p| p.address == peer)?;
        self.modes.get(p.best).and_then(TxVector::data_rate)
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
        self.ensure_modes();
        if self.modes.is_empty() {
            return self.core.vector(self.core.default_mode());
        }
        let i = self.peer_index(now, peer);
        if now - self.peers[i].last_update >= self.update_interval {
            self.update(now, i);
        }
        let n = self.modes.len();
        let sample = self.sampler.as_mut().map_or(1.0, RandomVariable::value);
        let k = if sample * 100.0 < self.look_around_percent && n > 1 {
            // A random mode other than the best.
            let pick = self.sampler.as_mut().map_or(0.0, RandomVariable::value);
            let other = ((pick * (n - 1) as f64) as usize).min(n - 2);
            if other >= self.peers[i].best {
                other + 1
            } else {
                other
            }
        } else {
            self.peers[i].best
        };
        self.peers[i].pending = Some(k);
        self.modes[k]
    }

    fn report_data_ok(&mut self, peer: Mac48Address, _ack_snr: f64, _data_snr: f64, _tx: &TxVector) {
        self.record(peer, true);
    }

    fn report_data_failed(&mut self, peer: Mac48Address) {
        self.record(peer, false);
    }
}
