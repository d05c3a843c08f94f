//! What one receiving PHY hears: the signals on its medium, its noise floor, the SINR of a frame
//! over the chunks where the interference is constant, and energy detection for CCA (ns-3's
//! `InterferenceHelper`, written from its documented semantics and the physics).
//!
//! Every signal the PHY sees (the frames it receives and those it only hears) is recorded as an
//! interval `[start, end)` with a constant received power in watts. The SINR of one signal at an
//! instant is its power over the noise floor plus the sum of the powers of the *other* signals
//! present then. Over the signal's duration, the instants where another signal starts or ends
//! cut it into chunks of constant SINR ([`InterferenceHelper::sinr_chunks`]); the probability
//! that a frame is received is the product, over its chunks, of a chunk success probability the
//! caller supplies (an error-rate model of its modulation and rate,
//! [`InterferenceHelper::success_probability`]).
//!
//! Intervals are half-open: a signal that starts when another ends does not overlap it.
//! Powers are summed afresh for every chunk (in the order the signals were added), so results
//! do not drift with the number of signals seen and are the same on every run.
//!
//! ```
//! use iodsim_core::Time;
//! use iodsim_models::wifi::{dbm_to_w, InterferenceHelper};
//!
//! let mut ih = InterferenceHelper::new(20e6); // a 20 MHz channel, noise figure 7 dB
//! let us = Time::from_micros;
//! let frame = ih.add(us(0), us(100), dbm_to_w(-70.0)).unwrap();
//! ih.add(us(40), us(70), dbm_to_w(-80.0)).unwrap(); // an interferer over part of the frame
//! let chunks = ih.sinr_chunks(frame).unwrap();
//! assert_eq!(chunks.len(), 3);
//! assert!(chunks[1].sinr < chunks[0].sinr);
//! ```

use iodsim_core::Time;
use std::fmt;

/// Boltzmann's constant (J/K), exact in the 2019 SI.
pub const BOLTZMANN: f64 = 1.380_649e-23;

/// Reference temperature of the thermal noise (K).
pub const NOISE_TEMPERATURE_K: f64 = 290.0;

/// ns-3's default receiver noise figure (`RxNoiseFigure`, dB).
pub const DEFAULT_NOISE_FIGURE_DB: f64 = 7.0;

/// Watts from dBm.
pub fn dbm_to_w(dbm: f64) -> f64 {
    10f64.powf((dbm - 30.0) / 10.0)
}

/// dBm from watts (−∞ for 0 W).
pub fn w_to_dbm(w: f64) -> f64 {
    10.0 * w.log10() + 30.0
}

/// Linear ratio from dB.
pub fn db_to_ratio(db: f64) -> f64 {
    10f64.powf(db / 10.0)
}

/// dB from a linear ratio.
pub fn ratio_to_db(ratio: f64) -> f64 {
    10.0 * ratio.log10()
}

/// Thermal noise power (W) at the receiver input: `k·T·B·NF` with `T` = 290 K, `B` the
/// bandwidth in Hz and `NF` the noise figure (given in dB).
pub fn noise_floor_w(width_hz: f64, noise_figure_db: f64) -> f64 {
    BOLTZMANN * NOISE_TEMPERATURE_K * width_hz * db_to_ratio(noise_figure_db)
}

/// Probability that the part of a signal within `[from, to)` is received, given its `chunks`
/// (in time order, as [`InterferenceHelper::sinr_chunks`] gives them): the product over the
/// chunks' overlaps with the window of `chunk_success(sinr, overlap)`, each clamped to [0, 1].
pub fn window_success<F>(chunks: &[SinrChunk], from: Time, to: Time, mut chunk_success: F) -> f64
where
    F: FnMut(f64, Time) -> f64,
{
    chunks
        .iter()
        .filter_map(|c| {
            let (a, b) = (c.start.max(from), c.end.min(to));
            (a < b).then(|| chunk_success(c.sinr, b - a).clamp(0.0, 1.0))
        })
        .product()
}

/// A signal recorded by an [`InterferenceHelper`]; ids are given in the order signals are
/// added, starting at 0, and are never reused by the same helper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SignalId(pub u64);

impl fmt::Display for SignalId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "signal {}", self.0)
    }
}

/// One signal on the medium, as one receiver hears it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signal {
    /// Its id.
    pub id: SignalId,
    /// When its first bit arrives.
    pub start: Time,
    /// When it is over (exclusive).
    pub end: Time,
    /// Received power (W), constant over the signal.
    pub power_w: f64,
}

impl Signal {
    /// Whether the signal is on the medium at `t` (`start <= t < end`).
    pub fn is_on_at(&self, t: Time) -> bool {
        self.start <= t && t < self.end
    }
}

/// A stretch of a signal over which its SINR is constant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SinrChunk {
    /// Start of the chunk.
    pub start: Time,
    /// End of the chunk (exclusive).
    pub end: Time,
    /// Power of the other signals during the chunk (W), without the noise floor.
    pub interference_w: f64,
    /// Signal over noise plus interference, linear.
    pub sinr: f64,
}

impl SinrChunk {
    /// Length of the chunk.
    pub fn duration(&self) -> Time {
        self.end - self.start
    }
}

/// Why an interference query could not be answered.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum InterferenceError {
    /// No signal with this id is recorded (never added, or forgotten).
    UnknownSignal(SignalId),
    /// The window asked for is not inside the signal.
    Window {
        /// The signal.
        id: SignalId,
        /// Its interval.
        signal: (Time, Time),
        /// The window asked for.
        window: (Time, Time),
    },
    /// A signal with `end < start`, or a power that is negative or not finite.
    BadSignal {
        /// Start given.
        start: Time,
        /// End given.
        end: Time,
        /// Power given (W).
        power_w: f64,
    },
}

impl fmt::Display for InterferenceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InterferenceError::UnknownSignal(id) => write!(f, "{id} is not recorded by this receiver"),
            InterferenceError::Window { id, signal, window } => write!(
                f,
                "window [{}, {}) is not inside {id}, which lasts [{}, {})",
                window.0, window.1, signal.0, signal.1
            ),
            InterferenceError::BadSignal { start, end, power_w } => write!(
                f,
                "a signal needs start <= end and a finite power >= 0 W; got [{start}, {end}) at {power_w} W"
            ),
        }
    }
}

impl std::error::Error for InterferenceError {}

/// The signals one receiver hears, its noise floor, and what follows from them.
#[derive(Clone, Debug)]
pub struct InterferenceHelper {
    signals: Vec<Signal>,
    next_id: u64,
    width_hz: f64,
    noise_figure_db: f64,
    /// `noise_floor_w(width_hz, noise_figure_db)`, kept with them (it is read for every chunk).
    noise_w: f64,
}

impl InterferenceHelper {
    /// An empty medium on a channel `width_hz` wide, with the default noise figure (7 dB).
    pub fn new(width_hz: f64) -> InterferenceHelper {
        InterferenceHelper {
            signals: Vec::new(),
            next_id: 0,
            width_hz,
            noise_figure_db: DEFAULT_NOISE_FIGURE_DB,
            noise_w: noise_floor_w(width_hz, DEFAULT_NOISE_FIGURE_DB),
        }
    }

    /// The channel width the noise is measured over (Hz).
    pub fn channel_width_hz(&self) -> f64 {
        self.width_hz
    }
    /// Sets the channel width (Hz), e.g. after a channel switch.
    pub fn set_channel_width_hz(&mut self, width_hz: f64) {
        self.width_hz = width_hz;
        self.noise_w = noise_floor_w(self.width_hz, self.noise_figure_db);
    }
    /// The receiver noise figure (dB).
    pub fn noise_figure_db(&self) -> f64 {
        self.noise_figure_db
    }
    /// Sets the receiver noise figure (dB).
    pub fn set_noise_figure_db(&mut self, nf_db: f64) {
        self.noise_figure_db = nf_db;
        self.noise_w = noise_floor_w(self.width_hz, self.noise_figure_db);
    }
    /// The noise floor `k·T·B·NF` (W) of this receiver.
    pub fn noise_floor_w(&self) -> f64 {
        self.noise_w
    }

    /// The noise floor over `width_hz` instead of the channel's width (a PPDU narrower than the
    /// channel is measured over its own width).
    pub fn noise_floor_over_w(&self, width_hz: f64) -> f64 {
        if width_hz == self.width_hz {
            self.noise_w
        } else {
            noise_floor_w(width_hz, self.noise_figure_db)
        }
    }

    /// Records a signal on `[start, end)` at `power_w` and returns its id; a malformed signal
    /// (`end < start`, a negative or non-finite power) is an error and is not recorded.
    ///
    /// Signals that can no longer overlap any signal still on the medium at `start` or later
    /// are forgotten here (those ending no later than the earliest start among the signals that
    /// end at or after `start`), so memory stays bounded by the signals that overlap in time.
    /// A signal is thus answered for until a signal is added after its end: ask for a frame's
    /// success at its end, as a PHY does. Signals are expected in non-decreasing `start` order
    /// (arrivals as they happen); an earlier one added later is not compared with signals
    /// forgotten meanwhile.
    pub fn add(&mut self, start: Time, end: Time, power_w: f64) -> Result<SignalId, InterferenceError> {
        if end < start || !power_w.is_finite() || power_w < 0.0 {
            return Err(InterferenceError::BadSignal { start, end, power_w });
        }
        self.forget_obsolete(start);
        let id = SignalId(self.next_id);
        self.next_id += 1;
        self.signals.push(Signal { id, start, end, power_w });
        Ok(id)
    }

    fn forget_obsolete(&mut self, now: Time) {
        let horizon =
            self.signals.iter().filter(|s| s.end >= now).map(|s| s.start).min().unwrap_or(now).min(now);
        self.signals.retain(|s| s.end > horizon);
    }

    /// Forgets every signal (ns-3 `EraseEvents`, on a channel switch).
    pub fn clear(&mut self) {
        self.signals.clear();
    }

    /// The recorded signals, in the order they were added.
    pub fn signals(&self) -> &[Signal] {
        &self.signals
    }

    /// A recorded signal.
    pub fn signal(&self, id: SignalId) -> Result<&Signal, InterferenceError> {
        self.signals.iter().find(|s| s.id == id).ok_or(InterferenceError::UnknownSignal(id))
    }

    /// Total received power (W) of the signals on the medium at `t`, leaving out `except`.
    /// The noise floor is not included.
    pub fn power_at_w(&self, t: Time, except: Option<SignalId>) -> f64 {
        self.signals.iter().filter(|s| Some(s.id) != except && s.is_on_at(t)).map(|s| s.power_w).sum()
    }

    /// SINR (linear) of signal `id` at instant `t` (which must be within it).
    pub fn sinr_at(&self, id: SignalId, t: Time) -> Result<f64, InterferenceError> {
        let s = *self.signal(id)?;
        if !s.is_on_at(t) {
            return Err(InterferenceError::Window { id, signal: (s.start, s.end), window: (t, t) });
        }
        Ok(s.power_w / (self.noise_floor_w() + self.power_at_w(t, Some(id))))
    }

    /// SNR (linear) of signal `id`: its power over the noise floor alone.
    pub fn snr(&self, id: SignalId) -> Result<f64, InterferenceError> {
        Ok(self.signal(id)?.power_w / self.noise_floor_w())
    }

    /// The chunks of constant SINR over the whole of signal `id`, in time order.
    pub fn sinr_chunks(&self, id: SignalId) -> Result<Vec<SinrChunk>, InterferenceError> {
        let s = *self.signal(id)?;
        self.sinr_chunks_in(id, s.start, s.end)
    }

    /// The chunks of constant SINR of signal `id` within `[from, to)` (e.g. only its payload),
    /// in time order. An empty window gives no chunk.
    pub fn sinr_chunks_in(
        &self,
        id: SignalId,
        from: Time,
        to: Time,
    ) -> Result<Vec<SinrChunk>, InterferenceError> {
        let s = *self.signal(id)?;
        if from < s.start || to > s.end || to < from {
            return Err(InterferenceError::Window { id, signal: (s.start, s.end), window: (from, to) });
        }
        let mut out = Vec::new();
        self.chunks_into(&s, from, to, self.noise_w, &mut Vec::new(), &mut out);
        Ok(out)
    }

    /// [`InterferenceHelper::sinr_chunks`] into `out` (cleared first), with `cuts` as scratch
    /// space: the allocation-free form a PHY calls for every reception.
    pub fn sinr_chunks_into(
        &self,
        id: SignalId,
        noise_w: f64,
        cuts: &mut Vec<Time>,
        out: &mut Vec<SinrChunk>,
    ) -> Result<(), InterferenceError> {
        let s = *self.signal(id)?;
        self.chunks_into(&s, s.start, s.end, noise_w, cuts, out);
        Ok(())
    }

    /// The chunks of `s` within `[from, to)` (inside the signal) into `out`, both vectors
    /// cleared first: cut at every start and end of another signal; the SINR over `noise`.
    fn chunks_into(
        &self,
        s: &Signal,
        from: Time,
        to: Time,
        noise: f64,
        cuts: &mut Vec<Time>,
        out: &mut Vec<SinrChunk>,
    ) {
        cuts.clear();
        out.clear();
        cuts.extend([from, to]);
        for o in self.signals.iter().filter(|o| o.id != s.id) {
            for t in [o.start, o.end] {
                if from < t && t < to {
                    cuts.push(t);
                }
            }
        }
        cuts.sort_unstable();
        cuts.dedup();
        out.extend(cuts.windows(2).map(|w| {
            let interference_w = self.power_at_w(w[0], Some(s.id));
            SinrChunk { start: w[0], end: w[1], interference_w, sinr: s.power_w / (noise + interference_w) }
        }));
    }

    /// Probability that signal `id` is received correctly over `[from, to)`: the product over
    /// its chunks of `chunk_success(sinr, duration)`, the probability that one chunk of that
    /// SINR (linear) and length is received without error (an error-rate model turns the
    /// duration into bits at the frame's rate). Each factor is clamped to `[0, 1]`.
    pub fn success_probability<F>(
        &self,
        id: SignalId,
        from: Time,
        to: Time,
        chunk_success: F,
    ) -> Result<f64, InterferenceError>
    where
        F: Fn(f64, Time) -> f64,
    {
        let chunks = self.sinr_chunks_in(id, from, to)?;
        Ok(window_success(&chunks, from, to, chunk_success))
    }

    /// Energy detection: whether the total power on the medium at `t` (every signal, no noise)
    /// exceeds `threshold_dbm`.
    pub fn is_busy(&self, t: Time, threshold_dbm: f64) -> bool {
        self.power_at_w(t, None) > dbm_to_w(threshold_dbm)
    }

    /// [`InterferenceHelper::busy_until`] with the threshold in watts (a PHY keeps it so).
    pub fn busy_until_w(&self, t: Time, threshold_w: f64) -> Option<Time> {
        if self.power_at_w(t, None) <= threshold_w {
            return None;
        }
        let mut cur = t;
        loop {
            let next = self.signals.iter().map(|s| s.end).filter(|&e| e > cur).min()?;
            if self.power_at_w(next, None) <= threshold_w {
                return Some(next);
            }
            cur = next;
        }
    }

    /// Energy detection: if the medium is busy at `t` for `threshold_dbm`, the first instant
    /// after `t` at which the total power no longer exceeds it, given the signals recorded
    /// now; `None` if it is idle at `t` (ns-3's `GetEnergyDuration`, as an instant).
    pub fn busy_until(&self, t: Time, threshold_dbm: f64) -> Option<Time> {
        // The power can only fall where a signal ends: the walk looks at the ends after `t` in
        // time order (a receiver hears few signals at once). It is zero after the last end, so
        // the walk always finds an instant.
        self.busy_until_w(t, dbm_to_w(threshold_dbm))
    }

    /// How long the medium stays busy from `t` for `threshold_dbm` (zero when idle).
    pub fn busy_duration(&self, t: Time, threshold_dbm: f64) -> Time {
        self.busy_until(t, threshold_dbm).map_or(Time::ZERO, |u| u - t)
    }
}
