//! Bianchi's analytical model of the 802.11 DCF in saturation (G. Bianchi, "Performance
//! analysis of the IEEE 802.11 distributed coordination function", IEEE JSAC 18(3), 2000), with
//! a finite retry limit: the reference the saturation tests compare the simulated cell with.
//!
//! `n` stations always have a frame; each transmits in a slot with probability τ, which depends
//! on the conditional collision probability p of its frames (the Markov chain of the backoff
//! stages, windows W·2^i up to W·2^m, at most `retry_limit` retransmissions):
//!
//! ```text
//! τ = Σ_{i=0..R} p^i / Σ_{i=0..R} p^i (W_i + 1) / 2,   W_i = W · 2^min(i, m)
//! p = 1 − (1 − τ)^(n − 1)
//! ```
//!
//! solved by bisection on p. The saturation throughput is then the payload carried per mean
//! slot: S = P_s·P_tr·L / ((1 − P_tr)·σ + P_tr·P_s·T_s + P_tr·(1 − P_s)·T_c), with
//! P_tr = 1 − (1 − τ)^n, P_s = n·τ·(1 − τ)^(n−1) / P_tr. The durations T_s (a success) and
//! T_c (a collision, until the medium is idle again for the others) come from the PHY timing
//! ([`Bianchi::basic`], [`Bianchi::rts_cts`]).
//!
//! ```
//! use iodsim_helpers::bianchi::Bianchi;
//! use iodsim_core::Time;
//!
//! // 802.11b at 1 Mb/s, 1000-byte UDP payloads (1064-byte MPDUs), basic access.
//! let us = Time::from_micros;
//! let b = Bianchi::basic(10, 32, 5, 6, us(20), us(10), us(50), us(8704), us(304), 8000);
//! let (p, s) = (b.collision_probability(), b.throughput_bps());
//! assert!((p - 0.290).abs() < 0.001 && (s / 1e6 - 0.740).abs() < 0.001);
//! ```

use iodsim_core::Time;

/// A saturated DCF cell in Bianchi's model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bianchi {
    /// Stations.
    pub stations: u32,
    /// The minimum window W (CWmin + 1 slots).
    pub w: u32,
    /// Backoff stages: the window stops doubling at W · 2^m.
    pub m: u32,
    /// Retransmissions before a frame is dropped (MaxSsrc − 1).
    pub retry_limit: u32,
    /// The slot σ.
    pub slot: Time,
    /// A successful transmission, until the medium is idle for the others again.
    pub t_success: Time,
    /// A collision, until the medium is idle for the others again.
    pub t_collision: Time,
    /// Payload bits per successful frame.
    pub payload_bits: u64,
}

impl Bianchi {
    /// Basic access: T_s = DATA + SIFS + ACK + DIFS; T_c = DATA + DIFS (the others cannot
    /// decode colliding frames, so they wait DIFS, not EIFS, after them).
    #[allow(clippy::too_many_arguments)]
    pub fn basic(
        stations: u32,
        w: u32,
        m: u32,
        retry_limit: u32,
        slot: Time,
        sifs: Time,
        difs: Time,
        data: Time,
        ack: Time,
        payload_bits: u64,
    ) -> Bianchi {
        Bianchi {
            stations,
            w,
            m,
            retry_limit,
            slot,
            t_success: data + sifs + ack + difs,
            t_collision: data + difs,
            payload_bits,
        }
    }

    /// RTS/CTS access: T_s = RTS + SIFS + CTS + SIFS + DATA + SIFS + ACK + DIFS; T_c = RTS +
    /// DIFS.
    #[allow(clippy::too_many_arguments)]
    pub fn rts_cts(
        stations: u32,
        w: u32,
        m: u32,
        retry_limit: u32,
        slot: Time,
        sifs: Time,
        difs: Time,
        (rts, cts, data, ack): (Time, Time, Time, Time),
        payload_bits: u64,
    ) -> Bianchi {
        Bianchi {
            stations,
            w,
            m,
            retry_limit,
            slot,
            t_success: rts + sifs + cts + sifs + data + sifs + ack + difs,
            t_collision: rts + difs,
            payload_bits,
        }
    }

    /// τ for a conditional collision probability `p`.
    fn tau_of(&self, p: f64) -> f64 {
        let (mut num, mut den, mut pi) = (0.0, 0.0, 1.0);
        for i in 0..=self.retry_limit {
            let window = f64::from(self.w) * 2f64.powi(i.min(self.m) as i32);
            num += pi;
            den += pi * (window + 1.0) / 2.0;
            pi *= p;
        }
        num / den
    }

    /// (p, τ): the fixed point, by bisection on p.
    pub fn solve(&self) -> (f64, f64) {
        let n = f64::from(self.stations.max(1));
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for _ in 0..200 {
            let p = 0.5 * (lo + hi);
            if 1.0 - (1.0 - self.tau_of(p)).powf(n - 1.0) > p {
                lo = p;
            } else {
                hi = p;
            }
        }
        let p = 0.5 * (lo + hi);
        (p, self.tau_of(p))
    }

    /// The probability that a transmitted frame collides.
    pub fn collision_probability(&self) -> f64 {
        self.solve().0
    }

    /// The saturation throughput (payload bits per second).
    pub fn throughput_bps(&self) -> f64 {
        let (_, tau) = self.solve();
        let n = f64::from(self.stations.max(1));
        let p_tr = 1.0 - (1.0 - tau).powf(n);
        let p_s = n * tau * (1.0 - tau).powf(n - 1.0) / p_tr;
        let mean_slot = (1.0 - p_tr) * self.slot.as_secs_f64()
            + p_tr * p_s * self.t_success.as_secs_f64()
            + p_tr * (1.0 - p_s) * self.t_collision.as_secs_f64();
        p_s * p_tr * self.payload_bits as f64 / mean_slot
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(n: u32) -> Bianchi {
        let us = Time::from_micros;
        Bianchi::basic(n, 32, 5, 6, us(20), us(10), us(50), us(8704), us(304), 8000)
    }

    #[test]
    fn one_station_never_collides_and_transmits_every_mean_backoff() {
        let (p, tau) = b(1).solve();
        assert!(p < 1e-12);
        assert!((tau - 2.0 / 33.0).abs() < 1e-12, "τ = 2 / (W + 1) at stage 0: {tau}");
        // S = L / (T_s + σ (1 − τ)/τ).
        let s = 8000.0 / (9068e-6 + 20e-6 * (1.0 - tau) / tau);
        assert!((b(1).throughput_bps() - s).abs() < 1e-6);
    }

    #[test]
    fn the_fixed_point_holds_and_more_stations_collide_more() {
        let mut last = 0.0;
        for n in [2, 5, 10, 20, 50] {
            let model = b(n);
            let (p, tau) = model.solve();
            assert!((1.0 - (1.0 - tau).powi(n as i32 - 1) - p).abs() < 1e-9, "n = {n}");
            assert!(p > last);
            last = p;
        }
    }
}
