//! Progress of a run in the format of ns-3's `ShowProgress` (IoD-Sim's `progress.log`), about
//! once per wall-clock second, to the log file; on stdout the same lines, or, when stdout is a
//! terminal, one bar redrawn in place (simulated time, speed-up, events per second).

use iodsim_core::{Simulation, Time};
use std::cell::RefCell;
use std::io::{IsTerminal, Write};
use std::rc::Rc;
use std::time::Instant;

/// Where progress lines go.
pub struct Progress {
    log: Vec<u8>,
    to_stdout: bool,
    started: Instant,
    last_wall: Instant,
    last_sim: Time,
    last_events: u64,
    last_check: Instant,
    check_every: Time,
    /// Draw a bar instead of printing lines (stdout is a terminal).
    bar: bool,
    /// The run's end, for the bar.
    duration: Time,
    last_bar: Instant,
}

impl Progress {
    /// A reporter for a run of `duration`; `to_stdout` also shows progress on stdout.
    pub fn new(to_stdout: bool, wall_start: &str, duration: Time) -> Progress {
        let now = Instant::now();
        let mut p = Progress {
            bar: to_stdout && std::io::stdout().is_terminal(),
            duration,
            last_bar: now,
            log: Vec::new(),
            to_stdout,
            started: now,
            last_wall: now,
            last_sim: Time::ZERO,
            last_events: 0,
            last_check: now,
            check_every: Time::from_millis(10),
        };
        p.line(&format!("Start wall clock: {wall_start}"));
        p
    }

    fn line(&mut self, text: &str) {
        self.log.extend_from_slice(text.as_bytes());
        self.log.push(b'\n');
        if self.to_stdout && !self.bar {
            println!("{text}");
        }
    }

    /// Redraws the bar: `[#####.....]  12.3 / 51.0 s  x 480.2 real time  1.21 M events/s`.
    fn draw(&mut self, sim: &Simulation) {
        if !self.bar || self.last_bar.elapsed().as_secs_f64() < 0.1 {
            return;
        }
        self.last_bar = Instant::now();
        let now = sim.now().as_secs_f64();
        let total = self.duration.as_secs_f64().max(1e-9);
        let done = ((now / total).clamp(0.0, 1.0) * 30.0) as usize;
        let wall = self.started.elapsed().as_secs_f64().max(1e-9);
        print!(
            "\r[{}{}] {now:7.1} / {total:.1} s  x{:8.1} real time  {:6.2} M events/s ",
            "#".repeat(done),
            ".".repeat(30 - done),
            now / wall,
            sim.events_executed() as f64 / wall / 1e6
        );
        let _ = std::io::stdout().flush();
    }

    /// Schedules the periodic checks on `sim`. The check events count as events, as ns-3's do.
    pub fn attach(this: &Rc<RefCell<Progress>>, sim: &mut Simulation) {
        let p = this.clone();
        sim.schedule(Time::ZERO, move |s| Progress::check(p, s)).expect("zero delay");
    }

    fn check(this: Rc<RefCell<Progress>>, sim: &mut Simulation) {
        let next = {
            let mut p = this.borrow_mut();
            let wall = p.last_wall.elapsed();
            if wall.as_secs_f64() >= 1.0 / 1.414 {
                let advanced = (sim.now() - p.last_sim).as_secs_f64();
                let speed = advanced / wall.as_secs_f64();
                let events = sim.events_executed() - p.last_events;
                let line = format!(
                    "{} ({speed:8.3}x real time) {events} events processed",
                    fixed_seconds(sim.now())
                );
                p.line(&line);
                p.last_wall = Instant::now();
                p.last_sim = sim.now();
                p.last_events = sim.events_executed();
            }
            p.draw(sim);
            p.adapt();
            p.check_every
        };
        if sim.events_pending() > 0 {
            let p = this.clone();
            sim.schedule(next, move |s| Progress::check(p, s)).expect("positive delay");
        }
    }

    /// Keeps checks about 0.1 s of wall time apart (ns-3's rule: change the simulated interval
    /// by at most a factor of two per check).
    fn adapt(&mut self) {
        let ratio = self.last_check.elapsed().as_secs_f64() / 0.1;
        self.last_check = Instant::now();
        let ns = self.check_every.as_nanos() as f64;
        let ns = if ratio > 1.414 {
            ns / (1.0 + (ratio - 1.0) / 2.0).min(2.0)
        } else if ratio < 1.0 / 1.414 {
            ns * (1.0 + (1.0 / ratio.max(1e-9) - 1.0) / 2.0).min(2.0)
        } else {
            ns
        };
        self.check_every = Time::from_nanos(ns.clamp(1.0, 1e10) as i64);
    }

    /// The closing lines, and the whole log text.
    pub fn finish(&mut self, wall_end: &str) -> Vec<u8> {
        if self.bar {
            println!();
        }
        self.line(&format!("End wall clock:  {wall_end}"));
        let secs = self.started.elapsed().as_secs();
        self.line(&format!("Elapsed wall clock: {secs}s"));
        let _ = std::io::stdout().flush();
        std::mem::take(&mut self.log)
    }
}

/// `+1.000000000s`: simulated time with nine decimals, as ns-3 prints it in logs.
pub fn fixed_seconds(t: Time) -> String {
    let ns = t.as_nanos();
    let sign = if ns < 0 { '-' } else { '+' };
    let abs = ns.unsigned_abs();
    format!("{sign}{}.{:09}s", abs / 1_000_000_000, abs % 1_000_000_000)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_print_with_nine_decimals() {
        assert_eq!(fixed_seconds(Time::from_millis(1500)), "+1.500000000s");
        assert_eq!(fixed_seconds(Time::ZERO), "+0.000000000s");
    }
}
