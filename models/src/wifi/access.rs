//! Channel access: when each access function of a MAC may transmit (IEEE 802.11-2020 10.3.4,
//! 10.23.2), computed as ns-3's `ChannelAccessManager` does, so that contention resolves as it
//! does there.
//!
//! The MAC knows when the medium was last busy ([`Medium`]: the end of the last busy period its
//! PHY reported, of its own transmission, of the NAV, of a wait for an ACK or CTS, and whether
//! the last reception failed, which adds EIFS). From these, the *access grant start* is the
//! latest of those ends plus SIFS. Each access function ([`Backoff`]: the DCF, an EDCA access
//! category, the beacon's) counts its backoff slots from AIFS after that (its AIFSN slots), and
//! may transmit once they are all gone:
//!
//! ```text
//! backoff start = max(the function's own backoff start, grant start + AIFSN · slot)
//! backoff end   = backoff start + remaining slots · slot
//! ```
//!
//! When the medium turns busy, [`Medium::update_backoff`] takes the whole idle slots since the
//! backoff start off the counter (a partial slot is lost; EDCA is credited one more, the slot
//! boundary at the end of AIFS). Counting goes on whether or not a frame is waiting (the
//! post-backoff drawn after every exchange runs down while the queue is empty).
//!
//! A frame queued while its function has no backoff left and is not already contending goes
//! without a random backoff if the medium is idle ([`Medium::immediate_access`]): a DCF one
//! DIFS after it was queued, an EDCA function at the next slot boundary ([`Medium::align`]);
//! if the medium is busy, it draws a backoff.

use iodsim_core::Time;

/// The parameters of one access function.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccessParams {
    /// Slots of AIFS after SIFS (2 for the DCF: DIFS).
    pub aifsn: u32,
    /// Contention window bounds (slots).
    pub cw_min: u32,
    /// See `cw_min`.
    pub cw_max: u32,
    /// Longest TXOP (zero: one frame exchange per access).
    pub txop_limit: Time,
    /// An EDCA function (credited the slot boundary at the end of AIFS; aligned to slot
    /// boundaries when queued on an idle medium).
    pub edca: bool,
}

/// The backoff state of one access function (ns-3 `Txop`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Backoff {
    /// Its parameters.
    pub params: AccessParams,
    /// The current contention window.
    pub cw: u32,
    /// Slots still to count.
    pub slots: u32,
    /// The instant from which they count (no earlier than AIFS after the medium was busy).
    pub start: Time,
    /// Whether it contends for the medium (has a frame and asked for access).
    pub requested: bool,
}

impl Backoff {
    /// A function with no backoff, its window at CWmin.
    pub fn new(params: AccessParams) -> Backoff {
        Backoff { params, cw: params.cw_min, slots: 0, start: Time::ZERO, requested: false }
    }

    /// Starts counting `slots` from `now` (ns-3 `StartBackoffNow`).
    pub fn start_now(&mut self, slots: u32, now: Time) {
        self.slots = slots;
        self.start = now;
    }

    /// The window after a failed attempt: doubled (2 · (cw + 1) − 1), at most CWmax.
    pub fn fail(&mut self) {
        self.cw = (2 * (self.cw + 1) - 1).clamp(self.params.cw_min, self.params.cw_max);
    }

    /// The window after a success or a drop.
    pub fn reset(&mut self) {
        self.cw = self.params.cw_min;
    }
}

/// What a MAC knows of the medium.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Medium {
    /// Slot time.
    pub slot: Time,
    /// SIFS.
    pub sifs: Time,
    /// EIFS − DIFS: SIFS plus an ACK at the lowest rate (added after a failed reception).
    pub eifs_no_difs: Time,
    /// The busy period the PHY reported: busy after `busy_from` until `busy_end`.
    pub busy_from: Time,
    /// See `busy_from`.
    pub busy_end: Time,
    /// The end of our own transmission.
    pub tx_end: Time,
    /// The end of the NAV.
    pub nav_end: Time,
    /// The end of the wait for an ACK or CTS (ns-3's ACK/CTS timeout ends).
    pub timeout_end: Time,
    /// The last reception's end, and whether it failed (then EIFS applies after it).
    pub rx_end: Time,
    /// See `rx_end`.
    pub rx_failed: bool,
}

impl Medium {
    /// A medium idle since the start.
    pub fn new(slot: Time, sifs: Time, eifs_no_difs: Time) -> Medium {
        Medium {
            slot,
            sifs,
            eifs_no_difs,
            busy_from: Time::ZERO,
            busy_end: Time::ZERO,
            tx_end: Time::ZERO,
            nav_end: Time::ZERO,
            timeout_end: Time::ZERO,
            rx_end: Time::ZERO,
            rx_failed: false,
        }
    }

    /// The instant after which the function may count its slots, less AIFS: the latest end of
    /// anything that kept the medium busy, plus SIFS (and EIFS − DIFS after a failed
    /// reception).
    pub fn grant_start(&self) -> Time {
        let rx = self.rx_end + if self.rx_failed { self.eifs_no_difs } else { Time::ZERO };
        rx.max(self.busy_end).max(self.tx_end).max(self.nav_end).max(self.timeout_end) + self.sifs
    }

    /// Whether the medium is busy at `now` (physically, by our transmission or by NAV). A
    /// physical busy period starting exactly now is not sensed yet: an access due now goes.
    pub fn is_busy(&self, now: Time) -> bool {
        (self.busy_from < now && now < self.busy_end) || self.tx_end > now || self.nav_end > now
    }

    /// The medium is (or will be, from `from`) busy until `until`.
    pub fn mark_busy(&mut self, from: Time, until: Time) {
        if from >= self.busy_end {
            self.busy_from = from;
        }
        self.busy_end = self.busy_end.max(until);
    }

    /// When `b` may start counting its remaining slots.
    pub fn backoff_start(&self, b: &Backoff) -> Time {
        b.start.max(self.grant_start() + self.slot * i64::from(b.params.aifsn))
    }

    /// When `b`'s backoff ends, if the medium stays idle.
    pub fn backoff_end(&self, b: &Backoff) -> Time {
        self.backoff_start(b) + self.slot * i64::from(b.slots)
    }

    /// Takes the whole idle slots counted by `at` off `b`'s backoff (ns-3 `UpdateBackoff`):
    /// called when the medium turns busy and before any decision.
    pub fn update_backoff(&self, b: &mut Backoff, at: Time) {
        let start = self.backoff_start(b);
        if start > at {
            return;
        }
        let mut whole = ((at - start).as_nanos() / self.slot.as_nanos().max(1)) as u32;
        if b.params.edca {
            // EDCA decrements at the slot boundary ending AIFS as well.
            whole += 1;
        }
        let n = whole.min(b.slots);
        b.slots -= n;
        b.start = start + self.slot * i64::from(n);
    }

    /// A frame is queued at `now` for `b`, which has no frame, no backoff left and is not
    /// contending (ns-3 `NeedBackoffUponAccess`): true if it must draw a backoff (the medium is
    /// busy); otherwise it goes without one, a DCF one AIFS after now.
    pub fn immediate_access(&self, b: &mut Backoff, now: Time) -> bool {
        if self.is_busy(now) {
            return true;
        }
        let delay =
            if b.params.edca { Time::ZERO } else { self.sifs + self.slot * i64::from(b.params.aifsn) };
        b.start = now + delay;
        false
    }

    /// An EDCA function asking for access with a backoff start later than AIFS after the
    /// grant start moves it to the next slot boundary after it (EDCA works on slot
    /// boundaries; ns-3 `RequestAccess`).
    pub fn align(&self, b: &mut Backoff) {
        let aifs_end = self.grant_start() + self.slot * i64::from(b.params.aifsn);
        if b.params.edca && b.start > aifs_end {
            let whole = (b.start - aifs_end).as_nanos() / self.slot.as_nanos().max(1);
            b.start = aifs_end + self.slot * (whole + 1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const US: fn(i64) -> Time = Time::from_micros;

    fn dcf() -> AccessParams {
        AccessParams { aifsn: 2, cw_min: 15, cw_max: 1023, txop_limit: Time::ZERO, edca: false }
    }
    fn medium() -> Medium {
        // 802.11a: 9 µs slots, 16 µs SIFS.
        Medium::new(US(9), US(16), US(16 + 44))
    }

    #[test]
    fn the_backoff_ends_aifs_and_its_slots_after_the_medium_was_busy() {
        let mut m = medium();
        m.mark_busy(US(100), US(500));
        let mut b = Backoff::new(dcf());
        b.start_now(3, US(100));
        // DIFS = 16 + 2 * 9 = 34 µs after 500, then 3 slots.
        assert_eq!(m.backoff_start(&b), US(534));
        assert_eq!(m.backoff_end(&b), US(534 + 27));
        // After a failed reception, EIFS: 60 µs more.
        m.rx_end = US(500);
        m.rx_failed = true;
        assert_eq!(m.backoff_end(&b), US(594 + 27));
    }

    #[test]
    fn a_busy_medium_freezes_the_count_and_a_partial_slot_is_lost_except_for_edca() {
        let mut m = medium();
        m.mark_busy(US(0), US(100));
        let mut dcf = Backoff::new(dcf());
        dcf.start_now(5, US(0));
        let mut edca = Backoff::new(AccessParams { aifsn: 3, edca: true, ..dcf.params });
        edca.start_now(5, US(0));
        // Idle from 100: DCF counts from 134, EDCA from 143; busy again at 150.
        m.update_backoff(&mut dcf, US(150));
        m.update_backoff(&mut edca, US(150));
        assert_eq!((dcf.slots, dcf.start), (4, US(143)), "one whole slot, 134..143");
        assert_eq!((edca.slots, edca.start), (4, US(152)), "no whole slot, but the AIFS boundary");
        // Resumed after the next busy period, the remaining slots.
        m.mark_busy(US(150), US(300));
        assert_eq!(m.backoff_end(&dcf), US(334 + 4 * 9));
    }

    #[test]
    fn a_frame_on_an_idle_medium_goes_a_difs_after_it_was_queued_or_at_the_next_edca_slot() {
        let m = medium();
        let mut b = Backoff::new(dcf());
        assert!(!m.immediate_access(&mut b, US(1000)));
        assert_eq!(m.backoff_end(&b), US(1034));
        let mut e = Backoff::new(AccessParams { aifsn: 3, edca: true, ..dcf() });
        assert!(!m.immediate_access(&mut e, US(1000)));
        m.align(&mut e);
        // The grid: 16 + 3 * 9 = 43 µs, then every 9 µs: 1000 falls after 997, so 1006.
        assert_eq!(m.backoff_end(&e), US(1006));
        let mut busy = medium();
        busy.mark_busy(US(990), US(1200));
        assert!(busy.immediate_access(&mut b, US(1000)), "busy: a backoff is drawn");
    }

    #[test]
    fn a_busy_period_starting_now_is_not_sensed_yet() {
        let mut m = medium();
        m.mark_busy(US(40), US(90));
        assert!(!m.is_busy(US(40)) && m.is_busy(US(41)) && !m.is_busy(US(90)));
    }

    #[test]
    fn the_window_doubles_up_to_cwmax_and_resets() {
        let mut b = Backoff::new(AccessParams { cw_min: 3, cw_max: 7, ..dcf() });
        b.fail();
        assert_eq!(b.cw, 7);
        b.fail();
        assert_eq!(b.cw, 7);
        b.reset();
        assert_eq!(b.cw, 3);
    }
}
