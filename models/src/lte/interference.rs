//! Interference at an LTE receiver (ns-3 `LteInterference` with its chunk processors): every
//! signal that reaches the PHY adds its PSD to the medium for its duration; during a reception
//! the SINR of each resource block is the received PSD over the noise plus every other signal,
//! evaluated on each interval between changes (a signal starting or ending) and averaged over
//! the reception weighted by the intervals' lengths, in linear units, as ns-3's
//! `LteChunkProcessor` does. The interference (with noise) and the received power are averaged
//! the same way.
//!
//! Nothing is scheduled: signal ends are kept with the signals and walked through when a chunk
//! is evaluated (at a new signal, at the end of the reception).
//!
//! ```
//! use iodsim_core::Time;
//! use iodsim_models::lte::interference::LteInterference;
//! use iodsim_models::spectrum::{SpectrumModel, SpectrumValue};
//! use std::rc::Rc;
//!
//! let model = Rc::new(SpectrumModel::from_centres(&[2.12e9], 180e3));
//! let mut i = LteInterference::new(SpectrumValue::constant(&model, 1e-20));
//! let ms = Time::from_millis(1);
//! let signal = SpectrumValue::constant(&model, 1e-18);
//! i.add_signal(Time::ZERO, signal.clone(), ms);
//! i.start_rx(Time::ZERO, &signal).unwrap();
//! // An interferer as strong as the noise for the second half.
//! i.add_signal(Time::from_micros(500), SpectrumValue::constant(&model, 1e-20), ms);
//! let avg = i.end_rx(ms).unwrap();
//! assert!((avg.sinr.values()[0] - (0.5 * 100.0 + 0.5 * 50.0)).abs() < 1e-9);
//! ```

use crate::spectrum::{ModelMismatch, SpectrumValue};
use iodsim_core::Time;

/// The averages of a reception.
#[derive(Clone, Debug, PartialEq)]
pub struct RxAverages {
    /// SINR per resource block (linear).
    pub sinr: SpectrumValue,
    /// Noise plus interference per block (W/Hz).
    pub interference: SpectrumValue,
    /// The received signal per block (W/Hz).
    pub rx_power: SpectrumValue,
}

/// Sums of value × seconds, for a time-weighted average.
#[derive(Clone, Debug)]
struct Accumulator {
    sinr: Vec<f64>,
    interference: Vec<f64>,
    rx_power: Vec<f64>,
    seconds: f64,
}

#[derive(Clone, Debug)]
struct Reception {
    signal: SpectrumValue,
    last_change: Time,
    sums: Accumulator,
}

/// The interference of one receiving spectrum PHY.
#[derive(Clone, Debug)]
pub struct LteInterference {
    noise: SpectrumValue,
    /// Signals on the medium: PSD and end.
    signals: Vec<(SpectrumValue, Time)>,
    rx: Option<Reception>,
    /// The buffers of the last reception, for the next.
    spare: Option<(SpectrumValue, Accumulator)>,
    /// Scratch: the medium's total per block.
    total: Vec<f64>,
}

impl LteInterference {
    /// A receiver with noise PSD `noise` (its model is the receiver's).
    pub fn new(noise: SpectrumValue) -> LteInterference {
        LteInterference { noise, signals: Vec::new(), rx: None, spare: None, total: Vec::new() }
    }

    /// Changes the noise PSD (and so the model): signals on the medium are forgotten and a
    /// reception in progress is aborted, as in ns-3.
    pub fn set_noise(&mut self, noise: SpectrumValue) {
        self.noise = noise;
        self.signals.clear();
        self.rx = None;
        self.spare = None;
    }

    /// The noise PSD.
    pub fn noise(&self) -> &SpectrumValue {
        &self.noise
    }

    /// Whether a reception is in progress.
    pub fn is_receiving(&self) -> bool {
        self.rx.is_some()
    }

    /// A signal of `psd` reaches the receiver at `now` for `duration`.
    pub fn add_signal(&mut self, now: Time, psd: SpectrumValue, duration: Time) {
        self.evaluate(now);
        self.signals.retain(|(_, end)| *end > now);
        self.signals.push((psd, now + duration));
    }

    /// A reception of `psd` starts (its signal is added at the same instant, before or after).
    /// Receptions starting at the same instant add up (they use different resource blocks).
    pub fn start_rx(&mut self, now: Time, psd: &SpectrumValue) -> Result<(), ModelMismatch> {
        match &mut self.rx {
            Some(rx) if rx.last_change == now && rx.sums.seconds == 0.0 => rx.signal.add_assign(psd),
            _ => {
                if !std::rc::Rc::ptr_eq(psd.model(), self.noise.model())
                    && **psd.model() != **self.noise.model()
                {
                    return Err(ModelMismatch);
                }
                // The buffers of the last reception are reused: one reception per subframe.
                let (mut signal, mut sums) = self.spare.take().unwrap_or_else(|| {
                    let n = psd.values().len();
                    let zeros = vec![0.0; n];
                    let sums = Accumulator {
                        sinr: zeros.clone(),
                        interference: zeros.clone(),
                        rx_power: zeros,
                        seconds: 0.0,
                    };
                    (psd.clone(), sums)
                });
                signal.values_mut().copy_from_slice(psd.values());
                for v in [&mut sums.sinr, &mut sums.interference, &mut sums.rx_power] {
                    v.iter_mut().for_each(|x| *x = 0.0);
                }
                sums.seconds = 0.0;
                self.rx = Some(Reception { signal, last_change: now, sums });
                Ok(())
            }
        }
    }

    /// The reception ends at `now`: its averages (`None` if none was in progress or it lasted
    /// no time).
    pub fn end_rx(&mut self, now: Time) -> Option<RxAverages> {
        let zeros = SpectrumValue::zeros(self.noise.model());
        let mut out = RxAverages { sinr: zeros.clone(), interference: zeros.clone(), rx_power: zeros };
        self.end_rx_into(now, &mut out).then_some(out)
    }

    /// [`LteInterference::end_rx`] into `out`'s buffers (of the receiver's model): false, and
    /// `out` untouched, if no reception was in progress or it lasted no time.
    pub fn end_rx_into(&mut self, now: Time, out: &mut RxAverages) -> bool {
        self.evaluate(now);
        let Some(rx) = self.rx.take() else { return false };
        let s = rx.sums.seconds;
        if s > 0.0 {
            let average = |v: &mut SpectrumValue, sums: &[f64]| {
                for (o, sum) in v.values_mut().iter_mut().zip(sums) {
                    *o = sum / s;
                }
            };
            average(&mut out.sinr, &rx.sums.sinr);
            average(&mut out.interference, &rx.sums.interference);
            average(&mut out.rx_power, &rx.sums.rx_power);
        }
        self.spare = Some((rx.signal, rx.sums));
        s > 0.0
    }

    /// Accumulates the reception from its last change to `now`, interval by interval between
    /// the ends of signals.
    fn evaluate(&mut self, now: Time) {
        let Some(rx) = &mut self.rx else { return };
        while rx.last_change < now {
            let from = rx.last_change;
            // The next instant the set of signals changes (an end), or now.
            let to =
                self.signals.iter().map(|(_, e)| *e).filter(|&e| e > from && e < now).min().unwrap_or(now);
            let seconds = (to - from).as_secs_f64();
            let n = rx.signal.values().len();
            // Every signal on the medium in this interval, summed per block (in the signals'
            // order, so each block's sum is the same as adding them one block at a time).
            self.total.clear();
            self.total.resize(n, 0.0);
            for (p, _) in self.signals.iter().filter(|(_, end)| *end > from) {
                for (t, v) in self.total.iter_mut().zip(p.values()) {
                    *t += v;
                }
            }
            for k in 0..n {
                let signal = rx.signal.values()[k];
                let interference = self.total[k] - signal + self.noise.values()[k];
                rx.sums.sinr[k] += signal / interference * seconds;
                rx.sums.interference[k] += interference * seconds;
                rx.sums.rx_power[k] += signal * seconds;
            }
            rx.sums.seconds += seconds;
            rx.last_change = to;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::SpectrumModel;
    use proptest::prelude::*;
    use std::rc::Rc;

    fn model(n: usize) -> Rc<SpectrumModel> {
        let centres: Vec<f64> = (0..n).map(|i| 2.12e9 + 180e3 * i as f64).collect();
        Rc::new(SpectrumModel::from_centres(&centres, 180e3))
    }

    fn psd(m: &Rc<SpectrumModel>, v: &[f64]) -> SpectrumValue {
        let mut p = SpectrumValue::zeros(m);
        p.values_mut().copy_from_slice(v);
        p
    }

    const MS: Time = Time::from_millis(1);

    /// Alone, the SINR is signal over noise; a signal on other blocks does not interfere; one
    /// that ended before the reception neither.
    #[test]
    fn only_overlapping_signals_interfere() {
        let m = model(2);
        let mut i = LteInterference::new(psd(&m, &[1.0, 1.0]));
        i.add_signal(Time::ZERO, psd(&m, &[5.0, 5.0]), MS);
        let t = MS + Time::from_micros(1);
        let s = psd(&m, &[10.0, 0.0]);
        i.add_signal(t, s.clone(), MS);
        i.add_signal(t, psd(&m, &[0.0, 3.0]), MS);
        i.start_rx(t, &s).unwrap();
        let avg = i.end_rx(t + MS).unwrap();
        assert_eq!(avg.sinr.values(), &[10.0, 0.0]);
        assert_eq!(avg.interference.values(), &[1.0, 4.0]);
        assert_eq!(avg.rx_power.values(), &[10.0, 0.0]);
        assert!(!i.is_receiving() && i.end_rx(t + MS).is_none());
    }

    /// Receptions starting together add up; a model other than the noise's is refused.
    #[test]
    fn simultaneous_receptions_combine() {
        let m = model(2);
        let mut i = LteInterference::new(psd(&m, &[1.0, 1.0]));
        let (a, b) = (psd(&m, &[4.0, 0.0]), psd(&m, &[0.0, 8.0]));
        i.add_signal(Time::ZERO, a.clone(), MS);
        i.add_signal(Time::ZERO, b.clone(), MS);
        i.start_rx(Time::ZERO, &a).unwrap();
        i.start_rx(Time::ZERO, &b).unwrap();
        assert_eq!(i.end_rx(MS).unwrap().sinr.values(), &[4.0, 8.0]);
        let other = model(3);
        assert_eq!(i.start_rx(MS, &SpectrumValue::zeros(&other)), Err(ModelMismatch));
    }

    proptest! {
        /// With interferers coming and going at random instants, the average SINR is the
        /// time-weighted mean of the piecewise SINR, worked out independently on a 1 µs grid.
        #[test]
        fn average_is_the_time_weighted_sinr(
            interferers in proptest::collection::vec((0i64..1000, 1i64..1500, 0.0f64..20.0), 0..6),
        ) {
            let m = model(1);
            let (noise, signal) = (1.0, 50.0);
            let mut i = LteInterference::new(psd(&m, &[noise]));
            i.add_signal(Time::ZERO, psd(&m, &[signal]), MS);
            i.start_rx(Time::ZERO, &psd(&m, &[signal])).unwrap();
            let mut sorted = interferers.clone();
            sorted.sort_by_key(|x| x.0);
            for &(start, len, p) in &sorted {
                i.add_signal(Time::from_micros(start), psd(&m, &[p]), Time::from_micros(len));
            }
            let got = i.end_rx(MS).unwrap().sinr.values()[0];
            let mut expect = 0.0;
            for us in 0..1000 {
                let interference: f64 = sorted
                    .iter()
                    .filter(|(s, l, _)| *s <= us && us < s + l)
                    .map(|x| x.2)
                    .sum();
                expect += signal / (noise + interference) / 1000.0;
            }
            prop_assert!((got - expect).abs() < 1e-9 * expect, "{got} vs {expect}");
        }
    }
}
