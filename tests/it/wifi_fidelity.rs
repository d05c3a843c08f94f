//! Wi-Fi under load and at range, against ns-3.37 and Bianchi's model.
//!
//! The ns-3 figures are from Debian's `libns3-dev` (3.37), running
//! `docs/ns3-comparison/wifi_cell.cc` and `wifi_assoc.cc` with the options written beside each
//! figure, averaged over the RngRun values given (measured 2026-12-23); the same options of
//! `iodsim_helpers::wifi_cell` build the same cell here.

use iodsim_core::{Simulation, Time};
use iodsim_helpers::bianchi::Bianchi;
use iodsim_helpers::wifi_cell::{AssociationStorm, CellReport, Loss, RateControl, StormReport, WifiCell};

/// Mean goodput and collision probability over runs `1..=runs`, and the mode most used.
fn mean(cell: &WifiCell, runs: u64) -> (f64, f64, String) {
    let reports: Vec<CellReport> = (1..=runs)
        .map(|run| {
            let mut sim = Simulation::with_seed(1, run);
            let counts = cell.build(&mut sim).expect("the cell builds");
            sim.run().expect("run");
            counts.report(cell)
        })
        .collect();
    let n = runs as f64;
    let g = reports.iter().map(|r| r.goodput_mbps).sum::<f64>() / n;
    let p = reports.iter().map(CellReport::collision_probability).sum::<f64>() / n;
    let mut modes = std::collections::BTreeMap::new();
    for r in &reports {
        for (m, c) in &r.modes {
            *modes.entry(m.clone()).or_insert(0) += c;
        }
    }
    let top = modes.into_iter().max_by_key(|(_, c)| *c).map(|(m, _)| m).unwrap_or_default();
    (g, p, top)
}

/// A cell of `n` stations 10 m from the AP (log-distance loss), 1000-byte datagrams offered
/// faster than the cell carries, measured from 2 s to 10 s.
fn saturated(standard: &str, mode: &str, n: usize, offered_bps: f64) -> WifiCell {
    WifiCell {
        stations: n,
        rate_control: RateControl::Constant(mode.into()),
        offered_bps,
        stop_s: 10.0,
        ..WifiCell::new(standard.parse().expect("a standard"))
    }
}

/// Bianchi's model of the same cell: 802.11b, 1 Mb/s long preamble, 1064-byte MPDUs (8704 µs),
/// ACK 304 µs, CWmin 31, CWmax 1023 (5 stages), MaxSsrc 7.
fn bianchi_11b(n: u32, rts: bool) -> Bianchi {
    let us = Time::from_micros;
    let (slot, sifs, difs) = (us(20), us(10), us(50));
    if rts {
        let (rts, cts) = (us(192 + 20 * 8), us(192 + 14 * 8));
        Bianchi::rts_cts(n, 32, 5, 6, slot, sifs, difs, (rts, cts, us(8704), us(304)), 8000)
    } else {
        Bianchi::basic(n, 32, 5, 6, slot, sifs, difs, us(8704), us(304), 8000)
    }
}

/// Relative difference.
fn off(got: f64, want: f64) -> f64 {
    (got / want - 1.0).abs()
}

/// DCF saturation at 802.11b 1 Mb/s, basic access: goodput and collision probability (the share
/// of data frames the AP did not receive) against ns-3 (`wifi_cell --standard=80211b --n=N
/// --rate=1650000 --start=2 --stop=10`, RngRun 1 to 10) and Bianchi's model.
///
/// Measured here over RngRun 1 to 10 (2026-12-23): 0.8330 / 0.062, 0.7916 / 0.169, 0.7377 /
/// 0.277, 0.6826 / 0.377 for 2, 5, 10, 20 stations. Within 1.5 % of ns-3's goodput and 5 % of
/// its collision probability (0.01 absolute where it is small: four runs of a few hundred
/// frames each); within 2 % of Bianchi's throughput. Bianchi's collision probability is 3 to
/// 7 % above both simulators': the model lets colliding stations contend again at once, where
/// they wait for their ACK timeout while the others resume.
#[test]
fn dcf_saturation_at_1_mbps_follows_ns3_and_bianchi() {
    let ns3 = [(2, 0.8338, 0.0609), (5, 0.7923, 0.1665), (10, 0.7410, 0.2733), (20, 0.6812, 0.3783)];
    for (n, g3, p3) in ns3 {
        let (g, p, mode) = mean(&saturated("802.11b", "DsssRate1Mbps", n, 1.65e6), 4);
        assert_eq!(mode, "DsssRate1Mbps");
        assert!(off(g, g3) < 0.015, "{n} stations: {g:.4} Mb/s, ns-3 {g3}");
        assert!(off(p, p3) < 0.05 || (p - p3).abs() < 0.01, "{n} stations: p = {p:.4}, ns-3 {p3}");
        let model = bianchi_11b(n as u32, false);
        let (gb, pb) = (model.throughput_bps() / 1e6, model.collision_probability());
        assert!(off(g, gb) < 0.02, "{n} stations: {g:.4} Mb/s, Bianchi {gb:.4}");
        assert!(off(p, pb) < 0.08 || (p - pb).abs() < 0.01, "{n} stations: p = {p:.4}, Bianchi {pb:.4}");
    }
}

/// Fifty stations: ns-3.37 carries 0.6233 Mb/s with p = 0.465 (RngRun 1 to 10), above Bianchi's
/// 0.585 and p = 0.546; iodsim 0.5894 and p = 0.492, within 1 % of the model and 5.5 % under
/// ns-3 (a known gap: docs/differences.md). Checked against the model; ns-3 within 7 %.
#[test]
fn dcf_saturation_with_fifty_stations_follows_bianchi() {
    let (g, p, _) = mean(&saturated("802.11b", "DsssRate1Mbps", 50, 1.65e6), 2);
    let model = bianchi_11b(50, false);
    let gb = model.throughput_bps() / 1e6;
    assert!(off(g, gb) < 0.03, "50 stations: {g:.4} Mb/s, Bianchi {gb:.4}");
    assert!(off(g, 0.6233) < 0.07, "50 stations: {g:.4} Mb/s, ns-3 0.6233");
    assert!(p > 0.45 && p < 0.55, "50 stations: p = {p:.4}");
}

/// RTS/CTS (RtsCtsThreshold 0): collisions cost an RTS, not a data frame, so the goodput
/// barely falls with the stations. ns-3 (`--rts=0`, RngRun 1 to 10): 0.8033 Mb/s for 5
/// stations, 0.7955 for 20; Bianchi's model 0.80 and 0.79.
#[test]
fn rts_cts_keeps_the_goodput_as_ns3_and_bianchi_do() {
    for (n, g3) in [(5, 0.8033), (20, 0.7955)] {
        let mut cell = saturated("802.11b", "DsssRate1Mbps", n, 3e6 / n as f64);
        cell.rts_threshold = 0;
        let (g, _, _) = mean(&cell, 2);
        assert!(off(g, g3) < 0.015, "{n} stations with RTS/CTS: {g:.4} Mb/s, ns-3 {g3}");
        let gb = bianchi_11b(n as u32, true).throughput_bps() / 1e6;
        assert!(off(g, gb) < 0.03, "{n} stations with RTS/CTS: {g:.4} Mb/s, Bianchi {gb:.4}");
    }
}

/// OFDM and HT at their top fixed rates (EDCA best effort for 802.11n), against ns-3
/// (`--manager=constant --mode=M --n=N --rate=R/N`, RngRun 1 to 10).
#[test]
fn dcf_saturation_at_54_mbps_and_mcs7_follows_ns3() {
    let cases = [
        ("802.11a", "OfdmRate54Mbps", 1, 60e6, 24.5412, 0.0),
        ("802.11a", "OfdmRate54Mbps", 10, 6e6, 23.1312, 0.3625),
        ("802.11a", "OfdmRate54Mbps", 20, 3e6, 21.8095, 0.4567),
        ("802.11n-5GHz", "HtMcs7", 10, 8e6, 23.7735, 0.3745),
    ];
    for (standard, mode, n, rate, g3, p3) in cases {
        let (g, p, _) = mean(&saturated(standard, mode, n, rate), 2);
        assert!(off(g, g3) < 0.015, "{standard} {mode}, {n} stations: {g:.3} Mb/s, ns-3 {g3}");
        assert!((p - p3).abs() < 0.02, "{standard} {mode}, {n} stations: p = {p:.4}, ns-3 {p3}");
    }
}

/// IdealWifiManager picks ns-3's rate at every distance (its thresholds come from the table-
/// based error model, as ns-3's) and carries the same goodput. One station, Friis loss at
/// 2.4 GHz (as IoD-Sim's paper_s1 channel), 802.11a offered 40 Mb/s: ns-3 (`--manager=ideal
/// --rate=40e6 --loss=friis --frequency=2.4e9 --distance=D`, RngRun 1 and 2).
#[test]
fn ideal_rate_control_at_range_matches_ns3() {
    let cases = [
        (10.0, 24.550, "OfdmRate54Mbps"),
        (300.0, 24.391, "OfdmRate54Mbps"),
        (400.0, 22.656, "OfdmRate48Mbps"),
        (500.0, 19.558, "OfdmRate36Mbps"),
    ];
    for (d, g3, mode3) in cases {
        let cell = WifiCell {
            rate_control: RateControl::Ideal,
            offered_bps: 40e6,
            distance_m: d,
            loss: Loss::Friis,
            frequency_hz: 2.4e9,
            ..WifiCell::new("802.11a".parse().expect("a standard"))
        };
        let (g, _, mode) = mean(&cell, 1);
        assert_eq!(mode, mode3, "at {d} m");
        assert!(off(g, g3) < 0.01, "at {d} m: {g:.3} Mb/s, ns-3 {g3}");
    }
}

/// Wide channels: the rate ns-3 settles on, and every datagram delivered (1.65 Mb/s offered,
/// Friis at 2.4 GHz; ns-3 `--manager=ideal --rate=1.65e6 --loss=friis --frequency=2.4e9`).
/// Before the table model and the width scaling of the feedback, 802.11ac at 100 m and
/// 802.11ax at 30 and 60 m delivered nothing here.
#[test]
fn wide_channels_keep_their_links_at_ns3s_rates() {
    let cases = [
        ("802.11ac", 30.0, "VhtMcs9"),
        ("802.11ac", 100.0, "VhtMcs7"),
        ("802.11ax-5GHz", 30.0, "HeMcs10"),
        ("802.11ax-5GHz", 60.0, "HeMcs9"),
        ("802.11ax-2.4GHz", 100.0, "HeMcs9"),
        ("802.11n-5GHz", 100.0, "HtMcs7"),
    ];
    for (standard, d, mode3) in cases {
        let cell = WifiCell {
            rate_control: RateControl::Ideal,
            distance_m: d,
            loss: Loss::Friis,
            frequency_hz: 2.4e9,
            ..WifiCell::new(standard.parse().expect("a standard"))
        };
        let (g, _, mode) = mean(&cell, 1);
        assert_eq!(mode, mode3, "{standard} at {d} m");
        assert!(off(g, 1.65) < 0.01, "{standard} at {d} m: {g:.3} Mb/s of 1.65");
    }
}

/// Throughput against distance at fixed rates falls off where ns-3's does (one station, log-
/// distance loss, 1000-byte datagrams from 1.5 s to 6 s; ns-3 `--manager=constant --mode=M
/// --distance=D --start=1.5 --stop=6`, RngRun 1): 54 Mb/s 24.597 at 10 m, 24.181 at 30 m,
/// nothing at 38 m; 6 Mb/s 4.978 at 50 m, nothing at 60 m (not even beacons: under the −82 dBm
/// preamble detection threshold); 802.11b 11 Mb/s 5.022 and 1 Mb/s 0.848 at 50 m, nothing at
/// 100 m.
#[test]
fn fixed_rate_goodput_against_distance_matches_ns3() {
    let cases = [
        ("802.11a", "OfdmRate54Mbps", 81e6, 10.0, 24.597),
        ("802.11a", "OfdmRate54Mbps", 81e6, 30.0, 24.181),
        ("802.11a", "OfdmRate54Mbps", 81e6, 38.0, 0.0),
        ("802.11a", "OfdmRate6Mbps", 9e6, 50.0, 4.978),
        ("802.11a", "OfdmRate6Mbps", 9e6, 60.0, 0.0),
        ("802.11b", "DsssRate11Mbps", 16e6, 50.0, 5.022),
        ("802.11b", "DsssRate1Mbps", 1.5e6, 50.0, 0.848),
        ("802.11b", "DsssRate11Mbps", 16e6, 100.0, 0.0),
    ];
    for (standard, mode, rate, d, g3) in cases {
        let cell = WifiCell {
            rate_control: RateControl::Constant(mode.into()),
            offered_bps: rate,
            distance_m: d,
            start_s: 1.5,
            stop_s: 6.0,
            ..WifiCell::new(standard.parse().expect("a standard"))
        };
        let (g, _, _) = mean(&cell, 1);
        if g3 == 0.0 {
            assert_eq!(g, 0.0, "{mode} at {d} m");
        } else {
            assert!(off(g, g3) < 0.015, "{mode} at {d} m: {g:.3} Mb/s, ns-3 {g3}");
        }
    }
}

/// Stations that start together associate as in ns-3: paper_s1's Wi-Fi settings (802.11n at
/// 2.4 GHz, DSSS 1 Mb/s, Friis), the association requests queued on AC_VO at the end of the
/// 120 ms scan, colliding again and again (CW 3 to 7), dropped after seven attempts and asked
/// again after `AssocRequestTimeout`. ns-3 (`wifi_assoc --n=N`, RngRun 1 to 20; 6 of the 20
/// runs of 30 stations abort in ns-3.37, the 14 others count): 10 stations, last associated
/// at 0.302 s on average, 40.1 requests, 12.8 responses; 30 stations, 1.351 s, 335.2 and
/// 54.4. Within 20 % of each mean over 20 runs.
#[test]
fn the_association_storm_resolves_as_in_ns3() {
    for (n, last3, req3, resp3) in [(10, 0.302, 40.1, 12.8), (30, 1.351, 335.2, 54.4)] {
        let storm = AssociationStorm { stations: n, distance_m: 10.0, stop_s: 2.5 };
        let reports: Vec<_> = (1..=20).map(|run| storm.run(run).expect("the storm runs")).collect();
        assert!(reports.iter().all(|r| r.associated == n), "{n} stations: {reports:?}");
        let avg = |f: &dyn Fn(&StormReport) -> f64| reports.iter().map(f).sum::<f64>() / 20.0;
        let last = avg(&|r| r.last_associated_s);
        let req = avg(&|r| r.assoc_requests as f64);
        let resp = avg(&|r| r.assoc_responses as f64);
        assert!(off(last, last3) < 0.2, "{n} stations: last associated at {last:.3} s, ns-3 {last3}");
        assert!(off(req, req3) < 0.2, "{n} stations: {req:.1} requests, ns-3 {req3}");
        assert!(off(resp, resp3) < 0.2, "{n} stations: {resp:.1} responses, ns-3 {resp3}");
    }
    // A hundred stations do not all make it within 5 s: ns-3.37 associates 60 of them and its
    // AP answers 145 requests (mean of its 6 runs that do not abort); runs differ by ±10.
    let storm = AssociationStorm { stations: 100, distance_m: 10.0, stop_s: 5.0 };
    let reports: Vec<_> = (1..=6).map(|run| storm.run(run).expect("the storm runs")).collect();
    let associated = reports.iter().map(|r| r.associated as f64).sum::<f64>() / 6.0;
    let resp = reports.iter().map(|r| r.assoc_responses as f64).sum::<f64>() / 6.0;
    assert!(off(associated, 60.0) < 0.2, "100 stations: {associated:.1} associated, ns-3 60");
    assert!(off(resp, 145.0) < 0.2, "100 stations: {resp:.1} responses, ns-3 145");
}

/// MinstrelWifiManager follows ns-3's (its sampling table, its four-stage retry chain, its
/// throughput ranking): the same rate at every distance and the goodput within 2 %. One
/// station offered 40 Mb/s (802.11a, Friis at 2.4 GHz), 16 Mb/s (802.11b, log-distance, 50 m),
/// 40 Mb/s (802.11g, 30 m); ns-3 `--manager=minstrel`, RngRun 1 to 3.
#[test]
fn minstrel_rate_control_matches_ns3() {
    let a = |d: f64| WifiCell {
        rate_control: RateControl::Minstrel,
        offered_bps: 40e6,
        distance_m: d,
        loss: Loss::Friis,
        frequency_hz: 2.4e9,
        ..WifiCell::new("802.11a".parse().expect("a standard"))
    };
    let other = |standard: &str, rate: f64, d: f64| WifiCell {
        rate_control: RateControl::Minstrel,
        offered_bps: rate,
        distance_m: d,
        ..WifiCell::new(standard.parse().expect("a standard"))
    };
    let cases = [
        (a(10.0), 24.419, "OfdmRate54Mbps"),
        (a(300.0), 24.269, "OfdmRate54Mbps"),
        (a(400.0), 22.136, "OfdmRate48Mbps"),
        (a(500.0), 17.103, "OfdmRate36Mbps"),
        (other("802.11b", 16e6, 50.0), 4.894, "DsssRate11Mbps"),
        (other("802.11g", 40e6, 30.0), 23.089, "ErpOfdmRate54Mbps"),
    ];
    for (cell, g3, mode3) in cases {
        let (g, _, mode) = mean(&cell, 2);
        let what = format!("{} at {} m", cell.standard, cell.distance_m);
        assert_eq!(mode, mode3, "{what}");
        assert!(off(g, g3) < 0.02, "{what}: {g:.3} Mb/s, ns-3 {g3}");
    }
}

/// ns-3 refuses Minstrel on HT devices (MinstrelHt serves them); so does the installer, with an
/// error that says what to use.
#[test]
fn minstrel_on_an_ht_device_is_refused_with_a_reason() {
    let cell = WifiCell {
        rate_control: RateControl::Minstrel,
        ..WifiCell::new("802.11n-5GHz".parse().expect("a standard"))
    };
    let mut sim = Simulation::new();
    let e = cell.build(&mut sim).err().expect("refused").to_string();
    assert!(e.contains("MinstrelHtWifiManager") && e.contains("802.11n"), "{e}");
}

/// MinstrelHtWifiManager follows ns-3's (its groups, airtime estimates, sampling rotation and
/// three-stage chain): the same rate used most and the goodput within 5 % on 802.11n, ac and
/// ax. One station saturating its uplink (80 Mb/s offered on 802.11n, 300 Mb/s on the wider
/// channels), Friis at 2.4 GHz, one stream, default guard intervals; ns-3
/// `--manager=minstrelht`, mean of RngRun 1 to 10; here runs 1 to 3. VHT frames are 4 µs
/// longer here (VHT-SIG-B, which ns-3 leaves out), 2 % of the goodput at these rates.
#[test]
fn minstrel_ht_rate_control_matches_ns3() {
    let cell = |standard: &str, d: f64| WifiCell {
        rate_control: RateControl::MinstrelHt,
        offered_bps: if standard.starts_with("802.11n") { 80e6 } else { 300e6 },
        distance_m: d,
        loss: Loss::Friis,
        frequency_hz: 2.4e9,
        ..WifiCell::new(standard.parse().expect("a standard"))
    };
    let cases = [
        (cell("802.11n-5GHz", 400.0), 19.092, "HtMcs5"),
        (cell("802.11n-5GHz", 500.0), 17.487, "HtMcs4"),
        (cell("802.11n-2.4GHz", 400.0), 18.957, "HtMcs5"),
        (cell("802.11ac", 100.0), 33.452, "VhtMcs8"),
        (cell("802.11ac", 200.0), 31.029, "VhtMcs5"),
        (cell("802.11ax-5GHz", 60.0), 33.305, "HeMcs9"),
        (cell("802.11ax-5GHz", 150.0), 32.294, "HeMcs7"),
        (cell("802.11ax-2.4GHz", 100.0), 25.419, "HeMcs9"),
    ];
    for (cell, g3, mode3) in cases {
        let (g, _, mode) = mean(&cell, 3);
        let what = format!("{} at {} m", cell.standard, cell.distance_m);
        assert_eq!(mode, mode3, "{what}");
        assert!(off(g, g3) < 0.05, "{what}: {g:.3} Mb/s, ns-3 {g3}");
    }
}
