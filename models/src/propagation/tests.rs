//! Each model against its closed form, computed here from the published formulas (spec §5), the
//! spec's worked numbers, chaining, the hybrid model's selection table, shadowing, delays and
//! bad values.

use super::*;
use crate::mobility::MobilityModel;
use crate::world::Building;
use iodsim_core::attribute::{AttrValue, Vector};
use iodsim_core::{AttrInput, Simulation};
use std::f64::consts::PI;

const C: f64 = 299_792_458.0;

fn node(sim: &mut Simulation, x: f64, y: f64, z: f64) -> ObjectId {
    let id = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).unwrap();
    move_to(sim, id, x, y, z);
    id
}

fn move_to(sim: &mut Simulation, id: ObjectId, x: f64, y: f64, z: f64) {
    let now = sim.now();
    sim.get_as_mut::<dyn MobilityModel>(id).unwrap().set_position(now, Vector::new(x, y, z));
}

fn model(sim: &mut Simulation, name: &str, attrs: &[(&str, AttrInput<'_>)]) -> ObjectId {
    sim.create_by_name(name, attrs).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Received power for 0 dBm sent from a node at `pa` to a node at `pb`, in a fresh world.
fn rx_at(name: &str, attrs: &[(&str, AttrInput<'_>)], pa: [f64; 3], pb: [f64; 3]) -> f64 {
    let mut sim = Simulation::new();
    let m = model(&mut sim, name, attrs);
    let a = node(&mut sim, pa[0], pa[1], pa[2]);
    let b = node(&mut sim, pb[0], pb[1], pb[2]);
    calc_rx_power(&mut sim, m, 0.0, a, b).unwrap()
}

#[track_caller]
fn close(got: f64, want: f64, tol: f64) {
    assert!((got - want).abs() <= tol, "got {got}, want {want} (tolerance {tol})");
}

// ---- distance-only models ------------------------------------------------------------------

#[test]
fn friis_matches_the_closed_form_and_the_spec_numbers() {
    for f in [900e6, 2.4e9, 5.15e9] {
        for system_loss in [1.0, 2.0] {
            for d in [1.0, 3.7, 50.0, 100.0, 1234.5] {
                let lambda = C / f;
                let want = 20.0 + 20.0 * (lambda / (4.0 * PI * d)).log10() - 10.0 * f64::log10(system_loss);
                let attrs = [("Frequency", f.into()), ("SystemLoss", system_loss.into())];
                let mut sim = Simulation::new();
                let m = model(&mut sim, "ns3::FriisPropagationLossModel", &attrs);
                let (a, b) = (node(&mut sim, 0.0, 0.0, 1.0), node(&mut sim, 0.0, d, 1.0));
                close(calc_rx_power(&mut sim, m, 20.0, a, b).unwrap(), want, 1e-9);
            }
        }
    }
    // Spec §5.1 at 2.4 GHz: 40.05 dB at 1 m, 74.03 dB at 50 m, 80.05 dB at 100 m.
    let friis = |d: f64, min_loss: f64| {
        let attrs = [("Frequency", 2.4e9.into()), ("MinLoss", min_loss.into())];
        -rx_at("ns3::FriisPropagationLossModel", &attrs, [0.0; 3], [d, 0.0, 0.0])
    };
    close(friis(1.0, 0.0), 40.05, 0.005);
    close(friis(50.0, 0.0), 74.03, 0.005);
    close(friis(100.0, 0.0), 80.05, 0.005);
    // At d = 0 the loss is MinLoss (0 by default: rx = tx); below MinLoss it is MinLoss.
    assert_eq!(friis(0.0, 0.0), 0.0);
    assert_eq!(friis(0.0, 30.0), 30.0);
    assert_eq!(friis(1.0, 60.0), 60.0);
    close(friis(100.0, 60.0), 80.05, 0.005);
}

#[test]
fn log_distance_matches_the_closed_form() {
    for (n, d0, l0) in [(3.0f64, 1.0f64, 46.6777f64), (2.5, 2.0, 40.0)] {
        let attrs = [("Exponent", n.into()), ("ReferenceDistance", d0.into()), ("ReferenceLoss", l0.into())];
        for d in [0.0, 0.5, d0, 10.0, 100.0, 765.4] {
            let want = if d <= d0 { -l0 } else { -l0 - 10.0 * n * (d / d0).log10() };
            close(rx_at("ns3::LogDistancePropagationLossModel", &attrs, [0.0; 3], [d, 0.0, 0.0]), want, 1e-9);
        }
    }
    // Defaults: 46.6777 + 30 log10(100) at 100 m.
    close(-rx_at("ns3::LogDistancePropagationLossModel", &[], [0.0; 3], [100.0, 0.0, 0.0]), 106.6777, 1e-9);
}

#[test]
fn three_log_distance_matches_the_closed_form_and_is_continuous() {
    let l0 = 46.6777;
    let want = |d: f64| {
        let (d0, d1, d2, n0, n1, n2) = (1.0, 200.0, 500.0, 1.9, 3.8, 3.8);
        let loss = if d < d0 {
            0.0
        } else if d < d1 {
            l0 + 10.0 * n0 * f64::log10(d / d0)
        } else if d < d2 {
            l0 + 10.0 * n0 * f64::log10(d1 / d0) + 10.0 * n1 * f64::log10(d / d1)
        } else {
            l0 + 10.0 * n0 * f64::log10(d1 / d0)
                + 10.0 * n1 * f64::log10(d2 / d1)
                + 10.0 * n2 * f64::log10(d / d2)
        };
        -loss
    };
    let rx = |d: f64| rx_at("ns3::ThreeLogDistancePropagationLossModel", &[], [0.0; 3], [d, 0.0, 0.0]);
    for d in [0.5, 1.0, 10.0, 199.0, 200.0, 300.0, 500.0, 2000.0] {
        close(rx(d), want(d), 1e-9);
    }
    assert_eq!(rx(0.5), 0.0); // no loss below Distance0
    close(rx(10.0), -(l0 + 19.0), 1e-9);
    close(rx(200.0 - 1e-9), rx(200.0), 1e-6);
    close(rx(500.0 - 1e-9), rx(500.0), 1e-6);
}

#[test]
fn range_and_fixed_rss() {
    let range = |d: f64| {
        rx_at("ns3::RangePropagationLossModel", &[("MaxRange", 100.0.into())], [0.0; 3], [d, 0.0, 0.0])
    };
    assert_eq!(range(100.0), 0.0);
    assert_eq!(range(100.001), OUT_OF_RANGE_DBM);
    assert_eq!(rx_at("ns3::RangePropagationLossModel", &[], [0.0; 3], [250.0, 0.0, 0.0]), 0.0);
    assert_eq!(rx_at("ns3::FixedRssLossModel", &[], [0.0; 3], [1e4, 0.0, 0.0]), -150.0);
    assert_eq!(rx_at("ns3::FixedRssLossModel", &[("Rss", (-42.5).into())], [0.0; 3], [1.0, 0.0, 0.0]), -42.5);
}

#[test]
fn nakagami_keeps_the_mean_power_and_is_reproducible() {
    // Received power (mW) ~ Gamma(m, P/m): mean P (the incoming power), variance P^2 / m, for
    // integer m (Erlang draws) and not (Gamma draws), in each distance field.
    for (d, m_value) in [(10.0, 1.0), (10.0, 1.5), (100.0, 0.75), (300.0, 3.0)] {
        let mut sim = Simulation::new();
        let m_attr = AttrInput::Value(AttrValue::Double(m_value));
        let field = if d < 80.0 {
            "m0"
        } else if d < 200.0 {
            "m1"
        } else {
            "m2"
        };
        let m = model(&mut sim, "ns3::NakagamiPropagationLossModel", &[(field, m_attr)]);
        let (a, b) = (node(&mut sim, 0.0, 0.0, 0.0), node(&mut sim, d, 0.0, 0.0));
        let n = 20_000;
        let mw: Vec<f64> =
            (0..n).map(|_| 10f64.powf(calc_rx_power(&mut sim, m, 10.0, a, b).unwrap() / 10.0)).collect();
        let mean = mw.iter().sum::<f64>() / f64::from(n);
        let var = mw.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / f64::from(n - 1);
        close(mean, 10.0, 0.3); // 10 dBm = 10 mW, within 3 %
        close(var / (100.0 / m_value), 1.0, 0.1); // within 10 %
    }
    let draws = |seed: u32, run: u64| {
        let mut sim = Simulation::with_seed(seed, run);
        let m = model(&mut sim, "ns3::NakagamiPropagationLossModel", &[]);
        let (a, b) = (node(&mut sim, 0.0, 0.0, 0.0), node(&mut sim, 50.0, 0.0, 0.0));
        (0..5).map(|_| calc_rx_power(&mut sim, m, 0.0, a, b).unwrap()).collect::<Vec<_>>()
    };
    assert_eq!(draws(33, 1), draws(33, 1));
    assert_ne!(draws(33, 1), draws(33, 2));
    // Each model instance draws from its own streams.
    let mut sim = Simulation::new();
    let m1 = model(&mut sim, "ns3::NakagamiPropagationLossModel", &[]);
    let m2 = model(&mut sim, "ns3::NakagamiPropagationLossModel", &[]);
    let (a, b) = (node(&mut sim, 0.0, 0.0, 0.0), node(&mut sim, 50.0, 0.0, 0.0));
    assert_ne!(
        calc_rx_power(&mut sim, m1, 0.0, a, b).unwrap(),
        calc_rx_power(&mut sim, m2, 0.0, a, b).unwrap()
    );
}

// ---- height-based models -------------------------------------------------------------------

/// Okumura–Hata, written out from spec §5.4.
fn hata(f_mhz: f64, env: &str, city: &str, hb: f64, hm: f64, d_km: f64) -> f64 {
    let lf = f_mhz.log10();
    if f_mhz <= 1500.0 {
        let a = match (city, f_mhz < 200.0) {
            ("Large", true) => 8.29 * (1.54 * hm).log10().powi(2) - 1.1,
            ("Large", false) => 3.2 * (11.75 * hm).log10().powi(2) - 4.97,
            _ => 0.8 + (1.1 * lf - 0.7) * hm - 1.56 * lf,
        };
        let l = 69.55 + 26.16 * lf - 13.82 * hb.log10() + (44.9 - 6.55 * hb.log10()) * d_km.log10() - a;
        match env {
            "SubUrban" => l - 2.0 * (f_mhz / 28.0).log10().powi(2) - 5.4,
            "OpenAreas" => l - 4.78 * lf * lf + 18.33 * lf - 40.94,
            _ => l,
        }
    } else {
        let (a, c) = if city == "Large" {
            (3.2 * (11.75 * hm).log10().powi(2), 3.0)
        } else {
            ((1.1 * lf - 0.7) * hm - (1.56 * lf - 0.8), 0.0)
        };
        46.3 + 33.9 * lf - 13.82 * hb.log10() + (44.9 - 6.55 * hb.log10()) * d_km.log10() - a + c
    }
}

#[test]
fn okumura_hata_matches_hata_and_cost231_hata() {
    for f in [150e6, 900e6, 1900e6, 2160e6] {
        for env in ["Urban", "SubUrban", "OpenAreas"] {
            for city in ["Small", "Medium", "Large"] {
                for d in [500.0, 1000.0, 5000.0] {
                    let attrs =
                        [("Frequency", f.into()), ("Environment", env.into()), ("CitySize", city.into())];
                    // The higher antenna is the base station, whichever end it is.
                    let rx = rx_at(
                        "ns3::OkumuraHataPropagationLossModel",
                        &attrs,
                        [0.0, 0.0, 1.5],
                        [d, 0.0, 30.0],
                    );
                    let d3 = (d * d + 28.5f64 * 28.5).sqrt();
                    close(-rx, hata(f / 1e6, env, city, 30.0, 1.5, d3 / 1000.0), 1e-9);
                }
            }
        }
    }
    // A worked number: 900 MHz, urban large city, h_b 30 m, h_m 1.5 m, 1 km: 126.42 dB.
    close(hata(900.0, "Urban", "Large", 30.0, 1.5, 1.0), 126.42, 0.01);
}

#[test]
fn cost231_matches_the_closed_form() {
    for f in [1.8e9f64, 2.3e9] {
        for d in [100.0f64, 1000.0, 4000.0] {
            let lf = (f / 1e6).log10();
            let c_h = 0.8 + (1.11 * lf - 0.7) * 3.0 - 1.56 * lf;
            let want = 46.3 + 33.9 * lf - 13.82 * 50f64.log10() - c_h
                + (44.9 - 6.55 * 50f64.log10()) * (d / 1000.0).log10()
                + 10.0;
            let rx = rx_at(
                "ns3::Cost231PropagationLossModel",
                &[("Frequency", f.into())],
                [0.0; 3],
                [d, 0.0, 0.0],
            );
            close(-rx, want, 1e-9);
        }
    }
    assert_eq!(rx_at("ns3::Cost231PropagationLossModel", &[], [0.0; 3], [0.5, 0.0, 0.0]), 0.0);
}

#[test]
fn kun_2600_mhz_matches_the_closed_form() {
    for d in [1.0f64, 10.0, 250.0, 3000.0] {
        close(
            rx_at("ns3::Kun2600MhzPropagationLossModel", &[], [0.0; 3], [0.0, d, 0.0]),
            -(36.0 + 26.0 * d.log10()),
            1e-9,
        );
    }
}

/// ITU-R P.1411 LoS, written out from spec §5.5.
fn i1411_los(f: f64, h1: f64, h2: f64, d: f64) -> f64 {
    let lambda = C / f;
    let lbp = (20.0 * (lambda.powi(2) / (8.0 * PI * h1 * h2)).log10()).abs();
    let rbp = 4.0 * h1 * h2 / lambda;
    let (lo, up) = if d <= rbp {
        (lbp + 20.0 * (d / rbp).log10(), lbp + 20.0 + 25.0 * (d / rbp).log10())
    } else {
        (lbp + 40.0 * (d / rbp).log10(), lbp + 20.0 + 40.0 * (d / rbp).log10())
    };
    (lo + up) / 2.0
}

/// ITU-R P.1411 NLoS over rooftops at ns-3's default street geometry, from spec §5.5.
fn i1411_nlos(f: f64, hr: f64, urban_large: bool, za: f64, zb: f64, d: f64) -> f64 {
    let (phi, w, l, b): (f64, f64, f64, f64) = (45.0, 20.0, 80.0, 50.0);
    let fm = f / 1e6;
    let lambda = C / f;
    let (hb, hm) = (za.max(zb), za.min(zb));
    let (dhb, dhm) = (hb - hr, hr - hm);
    let lori = 2.5 + 0.075 * (phi - 35.0);
    let lmsd = if lambda * d * d / (dhb * dhb) < l {
        let (lbsh, ka, kd) = if hb > hr {
            (-18.0 * (1.0 + dhb).log10(), if fm > 2000.0 { 71.4 } else { 54.0 }, 18.0)
        } else {
            let ka = if d < 500.0 { 54.0 - 1.6 * dhb * d / 1000.0 } else { 54.0 - 0.8 * dhb };
            (0.0, ka, 18.0 - 15.0 * dhb / za)
        };
        let kf = if fm > 2000.0 {
            -8.0
        } else if urban_large {
            -4.0 + 0.7 * (fm / 925.0 - 1.0)
        } else {
            -4.0 + 1.5 * (fm / 925.0 - 1.0)
        };
        lbsh + ka + kd * (d / 1000.0).log10() + kf * fm.log10() - 9.0 * b.log10()
    } else {
        let qm = if (hb - hr).abs() < 1.0 {
            b / d
        } else if hb > hr {
            2.35 * (dhb / d * (b / lambda).sqrt()).powf(0.9)
        } else {
            let theta = (dhb / b).atan();
            let rho = (dhb * dhb + b * b).sqrt();
            b / (2.0 * PI * d) * (lambda / rho).sqrt() * (1.0 / theta - 1.0 / (2.0 * PI + theta))
        };
        -10.0 * (qm * qm).log10()
    };
    let lbf = 32.4 + 20.0 * (d / 1000.0).log10() + 20.0 * fm.log10();
    let lrts = -8.2 - 10.0 * w.log10() + 10.0 * fm.log10() + 20.0 * dhm.log10() + lori;
    if lrts + lmsd > 0.0 {
        lbf + lrts + lmsd
    } else {
        lbf
    }
}

#[test]
fn itu_r_1411_los_matches_the_closed_form_on_both_sides_of_the_breakpoint() {
    for f in [2160e6, 2.4e9, 5.15e9] {
        let rbp = 4.0 * 10.0 * 1.5 / (C / f);
        for d in [20.0, 100.0, rbp, 1.5 * rbp, 3000.0] {
            // Heights 10 m and 1.5 m, at 3-D distance d.
            let attrs = [("Frequency", f.into())];
            let b = [(d * d - 8.5f64 * 8.5).sqrt(), 0.0, 1.5];
            let rx = rx_at("ns3::ItuR1411LosPropagationLossModel", &attrs, [0.0, 0.0, 10.0], b);
            close(-rx, i1411_los(f, 10.0, 1.5, d), 1e-9);
        }
    }
}

#[test]
fn itu_r_1411_nlos_matches_the_closed_form_in_every_branch() {
    // (transmitter z, receiver z, d): base above rooftops near (d_s < l) and far; base within 1 m
    // of the rooftops; base below the rooftops near and far.
    let cases =
        [(30.0, 1.5, 150.0), (30.0, 1.5, 800.0), (20.5, 1.5, 600.0), (15.0, 1.5, 30.0), (15.0, 1.5, 400.0)];
    for f in [900e6, 2160e6] {
        for (env, city) in [("Urban", "Large"), ("SubUrban", "Medium")] {
            for (za, zb, d) in cases {
                let attrs = [("Frequency", f.into()), ("Environment", env.into()), ("CitySize", city.into())];
                let dz: f64 = za - zb;
                let rx = rx_at(
                    "ns3::ItuR1411NlosOverRooftopPropagationLossModel",
                    &attrs,
                    [0.0, 0.0, za],
                    [(d * d - dz * dz).sqrt(), 0.0, zb],
                );
                close(-rx, i1411_nlos(f, 20.0, env == "Urban" && city == "Large", za, zb, d), 1e-9);
            }
        }
    }
}

#[test]
fn itu_r_1238_matches_the_closed_form_per_building_type() {
    for (kind, floors_apart, want_lf, power) in [
        ("Residential", 2u16, 8.0, 28.0),
        ("Office", 2, 19.0, 30.0),
        ("Commercial", 2, 9.0, 22.0),
        ("Office", 0, 0.0, 30.0),
    ] {
        let mut sim = Simulation::new();
        Building::create(
            &mut sim,
            &[("Boundaries", "0|50|0|50|0|30".into()), ("Type", kind.into()), ("NFloors", 10u32.into())],
        )
        .unwrap();
        let m = model(&mut sim, "ns3::ItuR1238PropagationLossModel", &[]);
        let z_b = 1.0 + 3.0 * f64::from(floors_apart);
        let (a, b) = (node(&mut sim, 5.0, 5.0, 1.0), node(&mut sim, 35.0, 45.0, z_b));
        let d = (30f64.powi(2) + 40f64.powi(2) + (z_b - 1.0).powi(2)).sqrt();
        let want = 20.0 * 2160f64.log10() + power * d.log10() + want_lf - 28.0;
        close(-calc_rx_power(&mut sim, m, 0.0, a, b).unwrap(), want, 1e-9);
    }
    let mut sim = Simulation::new();
    Building::create(&mut sim, &[("Boundaries", "0|50|0|50|0|30".into())]).unwrap();
    let m = model(&mut sim, "ns3::ItuR1238PropagationLossModel", &[]);
    let (a, b) = (node(&mut sim, 5.0, 5.0, 1.0), node(&mut sim, 100.0, 5.0, 1.0));
    let e = calc_rx_power(&mut sim, m, 0.0, a, b).unwrap_err().to_string();
    assert!(e.contains("same building") && e.contains("outdoor"), "{e}");
}

// ---- hybrid buildings ----------------------------------------------------------------------

/// Building 0: residential, concrete with windows (7 dB), 10 floors of 3 m, 2 x 2 rooms, at the
/// origin; building 1: stone blocks (12 dB), one floor, 2 km away.
fn city(sim: &mut Simulation) {
    Building::create(
        sim,
        &[
            ("Boundaries", "0|20|0|20|0|30".into()),
            ("NFloors", 10u32.into()),
            ("NRoomsX", 2u32.into()),
            ("NRoomsY", 2u32.into()),
        ],
    )
    .unwrap();
    Building::create(
        sim,
        &[("Boundaries", "2000|2020|0|20|0|10".into()), ("ExternalWallsType", "StoneBlocks".into())],
    )
    .unwrap();
}

/// Loss of the hybrid model without shadowing (all sigmas 0) between two points.
fn hybrid_loss(f: f64, pa: [f64; 3], pb: [f64; 3]) -> f64 {
    let mut sim = Simulation::new();
    city(&mut sim);
    let attrs = [
        ("Frequency", f.into()),
        ("ShadowSigmaOutdoor", 0.0.into()),
        ("ShadowSigmaIndoor", 0.0.into()),
        ("ShadowSigmaExtWalls", 0.0.into()),
    ];
    let m = model(&mut sim, "ns3::HybridBuildingsPropagationLossModel", &attrs);
    let a = node(&mut sim, pa[0], pa[1], pa[2]);
    let b = node(&mut sim, pb[0], pb[1], pb[2]);
    -calc_rx_power(&mut sim, m, 0.0, a, b).unwrap()
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn hybrid_outdoor_links_choose_by_distance_height_and_frequency() {
    let f = 2160e6;
    // Below Los2NlosThr (200 m): ITU-R P.1411 LoS.
    let (a, b) = ([100.0, 100.0, 10.0], [200.0, 100.0, 1.5]);
    close(hybrid_loss(f, a, b), i1411_los(f, 10.0, 1.5, dist(a, b)), 1e-9);
    // 200 m to 1000 m: NLoS over rooftops.
    let (a, b) = ([100.0, 100.0, 30.0], [700.0, 100.0, 1.5]);
    close(hybrid_loss(f, a, b), i1411_nlos(f, 20.0, true, 30.0, 1.5, dist(a, b)), 1e-9);
    // Beyond 1000 m with a node above the rooftops: Okumura-Hata (COST-231 at 2160 MHz).
    let (a, b) = ([100.0, 100.0, 30.0], [1600.0, 100.0, 1.5]);
    close(hybrid_loss(f, a, b), hata(2160.0, "Urban", "Large", 30.0, 1.5, dist(a, b) / 1000.0), 1e-9);
    // ... at 900 MHz the Hata formula proper.
    close(hybrid_loss(900e6, a, b), hata(900.0, "Urban", "Large", 30.0, 1.5, dist(a, b) / 1000.0), 1e-9);
    // ... above 2.3 GHz Kun 2600 MHz: 36 + 26 log10 d.
    close(hybrid_loss(2.4e9, a, b), 36.0 + 26.0 * dist(a, b).log10(), 1e-9);
    // Beyond 1000 m with both below the rooftops: still ITU-R P.1411.
    let (a, b) = ([100.0, 100.0, 15.0], [1600.0, 100.0, 1.5]);
    close(hybrid_loss(f, a, b), i1411_nlos(f, 20.0, true, 15.0, 1.5, dist(a, b)), 1e-9);
}

#[test]
fn hybrid_indoor_links_add_walls_and_height_gain() {
    let f = 2160e6;
    // Outdoor -> indoor on floor 4 (z = 10.5 m): ITU-R P.1411 + 7 dB walls - 6 dB height gain.
    let (a, b) = ([120.0, 10.0, 10.0], [10.0, 10.0, 10.5]);
    close(hybrid_loss(f, a, b), i1411_los(f, 10.0, 10.5, dist(a, b)) + 7.0 - 6.0, 1e-9);
    // ... beyond 1000 m with the transmitter above the rooftops: Okumura-Hata + walls, no gain.
    let (a, b) = ([1500.0, 10.0, 40.0], [10.0, 10.0, 10.5]);
    close(hybrid_loss(f, a, b), hata(2160.0, "Urban", "Large", 40.0, 10.5, dist(a, b) / 1000.0) + 7.0, 1e-9);
    // Indoor -> outdoor beyond 1000 m, receiver above the rooftops: walls and gain of the sender.
    let (a, b) = ([10.0, 10.0, 10.5], [1500.0, 10.0, 40.0]);
    close(
        hybrid_loss(f, a, b),
        hata(2160.0, "Urban", "Large", 40.0, 10.5, dist(a, b) / 1000.0) + 7.0 - 6.0,
        1e-9,
    );
    // Same building, floors 1 and 3, rooms (1,1) and (2,2): ITU-R P.1238 residential (28 log d,
    // 4 dB per floor) + 2 internal walls of 5 dB.
    let (a, b) = ([5.0, 5.0, 1.0], [15.0, 15.0, 7.0]);
    let i1238 = 20.0 * 2160f64.log10() + 28.0 * dist(a, b).log10() + 8.0 - 28.0;
    close(hybrid_loss(f, a, b), i1238 + 10.0, 1e-9);
    // Different buildings: ITU-R P.1411 (NLoS at 2 km) + both external walls (7 + 12 dB).
    let (a, b) = ([10.0, 10.0, 1.0], [2010.0, 10.0, 2.0]);
    close(hybrid_loss(f, a, b), i1411_nlos(f, 20.0, true, 1.0, 2.0, dist(a, b)) + 7.0 + 12.0, 1e-9);
}

#[test]
fn hybrid_loss_is_never_negative_and_heights_are_checked() {
    // Two nodes 1 cm apart in one room at 2160 MHz: ITU-R P.1238 gives −17.3 dB of "loss" (a
    // gain) in this building; the hybrid model floors it at 0.
    assert_eq!(hybrid_loss(2160e6, [10.0, 10.0, 1.0], [10.01, 10.0, 1.0]), 0.0);
    assert!(hybrid_loss(2160e6, [100.0, 100.0, 1.0], [100.5, 100.0, 1.0]) >= 0.0);
    let mut sim = Simulation::new();
    let m = model(&mut sim, "ns3::HybridBuildingsPropagationLossModel", &[]);
    let (a, b) = (node(&mut sim, 100.0, 0.0, -1.0), node(&mut sim, 0.0, 0.0, 1.0));
    let e = calc_rx_power(&mut sim, m, 0.0, a, b).unwrap_err();
    assert!(matches!(e, PropagationError::Height { z, .. } if z == -1.0), "{e}");
    assert!(e.to_string().contains("z >= 0"), "{e}");
}

#[test]
fn shadowing_is_drawn_once_per_ordered_pair_with_the_sigma_of_the_locations() {
    let mut sim = Simulation::with_seed(33, 1);
    city(&mut sim);
    let m = model(&mut sim, "ns3::HybridBuildingsPropagationLossModel", &[]);
    let a = node(&mut sim, 100.0, 100.0, 10.0);
    let b = node(&mut sim, 150.0, 100.0, 1.5);
    let c = node(&mut sim, 10.0, 10.0, 1.0); // indoor
    let hybrid_loss_only = |sim: &mut Simulation, x: ObjectId, y: ObjectId| {
        sim.with::<HybridBuildingsPropagationLossModel, _>(m, |h, sim| {
            let link = Link::new(sim, x, y).unwrap();
            h.loss_db(&link, &link.location_a().unwrap(), &link.location_b().unwrap()).unwrap()
        })
        .unwrap()
    };
    let s =
        |sim: &mut Simulation, x, y| -calc_rx_power(sim, m, 0.0, x, y).unwrap() - hybrid_loss_only(sim, x, y);
    let s_ab = s(&mut sim, a, b);
    let s_ba = s(&mut sim, b, a);
    let s_ac = s(&mut sim, a, c);
    // The values are N(0,1) draws of the model's own stream (the first automatic stream here,
    // as no variable was created before) scaled by the sigma: outdoor-outdoor 7 dB, outdoor-
    // indoor sqrt(7^2 + 5^2) dB.
    let mut check = Simulation::with_seed(33, 1);
    let mut normal = check.random_variable("ns3::NormalRandomVariable").unwrap();
    close(s_ab, 7.0 * normal.value(), 1e-9);
    close(s_ba, 7.0 * normal.value(), 1e-9);
    close(s_ac, 74f64.sqrt() * normal.value(), 1e-9);
    assert_ne!(s_ab, s_ba);
    // Fixed for the run: moving the nodes (even indoors) changes the loss, not the shadowing.
    move_to(&mut sim, b, 5.0, 15.0, 4.0);
    move_to(&mut sim, c, 400.0, 10.0, 1.0);
    close(s(&mut sim, a, b), s_ab, 1e-9);
    close(s(&mut sim, b, a), s_ba, 1e-9);
    close(s(&mut sim, a, c), s_ac, 1e-9);
    // Reproducible per seed and run; another run gives other values.
    let first = |run: u64| {
        let mut sim = Simulation::with_seed(33, run);
        let m = model(&mut sim, "ns3::HybridBuildingsPropagationLossModel", &[]);
        let a = node(&mut sim, 100.0, 100.0, 10.0);
        let b = node(&mut sim, 150.0, 100.0, 1.5);
        calc_rx_power(&mut sim, m, 0.0, a, b).unwrap()
    };
    assert_eq!(first(1), first(1));
    assert_ne!(first(1), first(2));
    // Two model instances have their own streams.
    let mut sim = Simulation::new();
    let m1 = model(&mut sim, "ns3::HybridBuildingsPropagationLossModel", &[]);
    let m2 = model(&mut sim, "ns3::HybridBuildingsPropagationLossModel", &[]);
    let (a, b) = (node(&mut sim, 0.0, 0.0, 10.0), node(&mut sim, 50.0, 0.0, 1.5));
    assert_ne!(
        calc_rx_power(&mut sim, m1, 0.0, a, b).unwrap(),
        calc_rx_power(&mut sim, m2, 0.0, a, b).unwrap()
    );
}

#[test]
fn oh_buildings_adds_walls_to_okumura_hata() {
    let mut sim = Simulation::new();
    city(&mut sim);
    let zero = [
        ("ShadowSigmaOutdoor", 0.0.into()),
        ("ShadowSigmaIndoor", 0.0.into()),
        ("ShadowSigmaExtWalls", 0.0.into()),
    ];
    let m = model(&mut sim, "ns3::OhBuildingsPropagationLossModel", &zero);
    let out = node(&mut sim, 1000.0, 10.0, 30.0);
    let inside = node(&mut sim, 10.0, 10.0, 1.5);
    let inside2 = node(&mut sim, 5.0, 5.0, 1.5); // room (1, 1); `inside` is in room (2, 2)
    let far = node(&mut sim, 2010.0, 10.0, 1.5);
    let d = |p: [f64; 3], q: [f64; 3]| dist(p, q) / 1000.0;
    let oh = hata(2160.0, "Urban", "Large", 30.0, 1.5, d([1000.0, 10.0, 30.0], [10.0, 10.0, 1.5]));
    close(-calc_rx_power(&mut sim, m, 0.0, out, inside).unwrap(), oh + 7.0, 1e-9);
    close(-calc_rx_power(&mut sim, m, 0.0, inside, out).unwrap(), oh + 7.0, 1e-9);
    close(-calc_rx_power(&mut sim, m, 0.0, inside, inside2).unwrap(), 10.0, 1e-9); // 2 internal walls
    let oh_far = hata(2160.0, "Urban", "Large", 1.5, 1.5, d([10.0, 10.0, 1.5], [2010.0, 10.0, 1.5]));
    close(-calc_rx_power(&mut sim, m, 0.0, inside, far).unwrap(), oh_far + 19.0, 1e-9);
    // 1 cm apart outdoors, Okumura-Hata's distance term goes far below zero: floored at 0.
    let out2 = node(&mut sim, 1000.01, 10.0, 30.0);
    assert!(hata(2160.0, "Urban", "Large", 30.0, 30.0, 1e-5) < 0.0);
    assert_eq!(calc_rx_power(&mut sim, m, 0.0, out, out2).unwrap(), 0.0);
}

// ---- chaining ------------------------------------------------------------------------------

#[test]
fn next_models_apply_in_order_and_loops_are_errors() {
    let mut sim = Simulation::new();
    let friis = model(&mut sim, "ns3::FriisPropagationLossModel", &[("Frequency", 2.4e9.into())]);
    let (a, b) = (node(&mut sim, 0.0, 0.0, 0.0), node(&mut sim, 100.0, 0.0, 0.0));
    let alone = calc_rx_power(&mut sim, friis, 20.0, a, b).unwrap();
    close(alone, 20.0 - 80.05, 0.005);
    // A Next given as a recipe is created with the model; paths traverse it.
    sim.set_attribute(friis, "Next", "ns3::LogDistancePropagationLossModel[Exponent=2]").unwrap();
    sim.push_root("LossList", friis);
    let chained = calc_rx_power(&mut sim, friis, 20.0, a, b).unwrap();
    close(chained, alone - 46.6777 - 40.0, 1e-9);
    sim.config().set("/LossList/0/Next/Exponent", 3.0).unwrap();
    close(calc_rx_power(&mut sim, friis, 20.0, a, b).unwrap(), alone - 46.6777 - 60.0, 1e-9);
    // A chain ending in FixedRss gives its Rss.
    let log = sim.get_as::<dyn PropagationLossModel>(friis).unwrap().next().unwrap();
    let fixed = model(&mut sim, "ns3::FixedRssLossModel", &[("Rss", (-70.0).into())]);
    sim.set_attribute(log, "Next", AttrValue::Pointer(Some(fixed))).unwrap();
    assert_eq!(calc_rx_power(&mut sim, friis, 20.0, a, b).unwrap(), -70.0);
    // Looping back is an error naming the chain.
    sim.set_attribute(fixed, "Next", AttrValue::Pointer(Some(friis))).unwrap();
    let e = calc_rx_power(&mut sim, friis, 20.0, a, b).unwrap_err();
    assert_eq!(e, PropagationError::Cycle { chain: vec![friis, log, fixed, friis] });
    assert!(e.to_string().contains("loops through Next"), "{e}");
}

// ---- delays --------------------------------------------------------------------------------

#[test]
fn delay_models() {
    let mut sim = Simulation::new();
    let cs = model(&mut sim, "ns3::ConstantSpeedPropagationDelayModel", &[]);
    let a = node(&mut sim, 0.0, 0.0, 0.0);
    let b = node(&mut sim, C, 0.0, 0.0);
    let c = node(&mut sim, 100.0, 0.0, 0.0);
    assert_eq!(propagation_delay(&mut sim, cs, a, b).unwrap(), Time::from_secs(1));
    // 100 m / c = 333.564 ns, rounded to the nearest ns.
    assert_eq!(propagation_delay(&mut sim, cs, a, c).unwrap(), Time::from_nanos(334));
    sim.set_attribute(cs, "Speed", 340.0).unwrap();
    let d = node(&mut sim, 34.0, 0.0, 0.0);
    assert_eq!(propagation_delay(&mut sim, cs, a, d).unwrap(), Time::from_millis(100));
    let r = model(
        &mut sim,
        "ns3::RandomPropagationDelayModel",
        &[("Variable", "ns3::ConstantRandomVariable[Constant=0.25]".into())],
    );
    assert_eq!(propagation_delay(&mut sim, r, a, b).unwrap(), Time::from_millis(250));
    let r = model(&mut sim, "ns3::RandomPropagationDelayModel", &[]);
    let delays: Vec<Time> = (0..50).map(|_| propagation_delay(&mut sim, r, a, c).unwrap()).collect();
    assert!(delays.iter().all(|t| *t >= Time::ZERO && *t <= Time::from_secs(1)));
    assert!(delays.windows(2).any(|w| w[0] != w[1]));
}

// ---- bad values ----------------------------------------------------------------------------

#[test]
fn bad_values_are_rejected_with_clear_errors() {
    let mut sim = Simulation::new();
    let e = sim
        .create_by_name("ns3::FriisPropagationLossModel", &[("SystemLoss", 0.5.into())])
        .unwrap_err()
        .to_string();
    assert!(e.contains("SystemLoss") && e.contains(">= 1") && e.contains("0.5"), "{e}");
    let e = sim
        .create_by_name("ns3::OkumuraHataPropagationLossModel", &[("Environment", "City".into())])
        .unwrap_err()
        .to_string();
    assert!(e.contains("one of Urban, SubUrban, OpenAreas") && e.contains("City"), "{e}");
    let e = sim
        .create_by_name("ns3::HybridBuildingsPropagationLossModel", &[("CitySize", "Huge".into())])
        .unwrap_err()
        .to_string();
    assert!(e.contains("one of Small, Medium, Large"), "{e}");
    let e =
        sim.create_by_name("ns3::FriisPropagationLossModel", &[("Frequency", (-1.0).into())]).unwrap_err();
    assert!(e.to_string().contains("Frequency"), "{e}");

    // Frequency 0 passes the range but not the model's check: at evaluation and at start.
    let friis = model(&mut sim, "ns3::FriisPropagationLossModel", &[("Frequency", 0.0.into())]);
    let (a, b) = (node(&mut sim, 0.0, 0.0, 0.0), node(&mut sim, 10.0, 0.0, 0.0));
    let e = calc_rx_power(&mut sim, friis, 0.0, a, b).unwrap_err().to_string();
    assert!(
        e.contains("ns3::FriisPropagationLossModel") && e.contains("Frequency must be a finite number > 0"),
        "{e}"
    );
    let e = sim.run().unwrap_err().to_string();
    assert!(e.contains("Frequency must be"), "{e}");

    let mut sim = Simulation::new();
    model(&mut sim, "ns3::ThreeLogDistancePropagationLossModel", &[("Distance1", 600.0.into())]);
    let e = sim.run().unwrap_err().to_string();
    assert!(e.contains("Distance0 < Distance1 < Distance2") && e.contains("600"), "{e}");

    let mut sim = Simulation::new();
    let naka = model(&mut sim, "ns3::NakagamiPropagationLossModel", &[("m1", 0.0.into())]);
    let (a, b) = (node(&mut sim, 0.0, 0.0, 0.0), node(&mut sim, 100.0, 0.0, 0.0));
    let e = calc_rx_power(&mut sim, naka, 0.0, a, b).unwrap_err().to_string();
    assert!(e.contains("m1 must be"), "{e}");

    // Heights the models cannot use, and ends that are not mobility models.
    let oh = model(&mut sim, "ns3::OkumuraHataPropagationLossModel", &[]);
    let e = calc_rx_power(&mut sim, oh, 0.0, a, b).unwrap_err();
    assert!(matches!(e, PropagationError::Height { node, .. } if node == a), "{e}");
    assert!(e.to_string().contains("z > 0") && e.to_string().contains("z = 0"), "{e}");
    let e = calc_rx_power(&mut sim, oh, 0.0, oh, b).unwrap_err();
    assert!(matches!(e, PropagationError::Mobility { node, .. } if node == oh), "{e}");
    let e = calc_rx_power(&mut sim, a, 0.0, a, b).unwrap_err();
    assert!(matches!(e, PropagationError::Model { model, .. } if model == a), "{e}");
}

#[test]
fn buildings_attributes_are_shared_through_the_base_interface() {
    let mut sim = Simulation::new();
    let h =
        model(&mut sim, "ns3::HybridBuildingsPropagationLossModel", &[("ShadowSigmaOutdoor", 2.0.into())]);
    sim.push_root("LossList", h);
    sim.config().set("/LossList/0/$ns3::BuildingsPropagationLossModel/InternalWallLoss", 3.0).unwrap();
    assert_eq!(sim.attribute(h, "InternalWallLoss").unwrap().as_f64(), Some(3.0));
    assert_eq!(sim.attribute(h, "ShadowSigmaOutdoor").unwrap().as_f64(), Some(2.0));
    assert_eq!(sim.attribute(h, "Frequency").unwrap().as_f64(), Some(2160e6));
    let b = sim.get_as::<dyn BuildingsPropagationLossModel>(h).unwrap().buildings();
    assert_eq!(b.sigma_db(&crate::world::Location::Outdoor, &crate::world::Location::Outdoor), 2.0);
    assert_eq!(height_gain_db(1), 0.0);
    assert_eq!(height_gain_db(4), -6.0);
}

#[test]
fn hybrid_passes_environment_city_and_rooftop_to_its_sub_models() {
    let loss = |attrs: &[(&str, AttrInput<'_>)], pa: [f64; 3], pb: [f64; 3]| {
        let mut sim = Simulation::new();
        let mut all = vec![("ShadowSigmaOutdoor", 0.0.into())];
        all.extend(attrs.iter().cloned());
        let m = model(&mut sim, "ns3::HybridBuildingsPropagationLossModel", &all);
        let (a, b) = (node(&mut sim, pa[0], pa[1], pa[2]), node(&mut sim, pb[0], pb[1], pb[2]));
        -calc_rx_power(&mut sim, m, 0.0, a, b).unwrap()
    };
    let suburban =
        [("Frequency", 900e6.into()), ("Environment", "SubUrban".into()), ("CitySize", "Medium".into())];
    let (a, b) = ([0.0, 0.0, 30.0], [1500.0, 0.0, 1.5]);
    close(loss(&suburban, a, b), hata(900.0, "SubUrban", "Medium", 30.0, 1.5, dist(a, b) / 1000.0), 1e-9);
    let (a, b) = ([0.0, 0.0, 30.0], [600.0, 0.0, 1.5]);
    close(loss(&suburban, a, b), i1411_nlos(900e6, 20.0, false, 30.0, 1.5, dist(a, b)), 1e-9);
    // With the rooftops at 40 m a 30 m antenna is below them: beyond 1000 m it stays ITU-R P.1411.
    let (a, b) = ([0.0, 0.0, 30.0], [1500.0, 0.0, 1.5]);
    close(
        loss(&[("RooftopLevel", 40.0.into())], a, b),
        i1411_nlos(2160e6, 40.0, true, 30.0, 1.5, dist(a, b)),
        1e-9,
    );
    // Los2NlosThr moves the LoS/NLoS boundary.
    let (a, b) = ([0.0, 0.0, 30.0], [300.0, 0.0, 1.5]);
    close(loss(&[("Los2NlosThr", 400.0.into())], a, b), i1411_los(2160e6, 30.0, 1.5, dist(a, b)), 1e-9);
}

#[test]
fn links_are_evaluated_at_the_current_simulated_time() {
    use crate::mobility::ConstantVelocityMobilityModel;
    use std::cell::RefCell;
    use std::rc::Rc;
    let mut sim = Simulation::new();
    let m = model(&mut sim, "ns3::LogDistancePropagationLossModel", &[]);
    let delay = model(&mut sim, "ns3::ConstantSpeedPropagationDelayModel", &[("Speed", 10.0.into())]);
    let a = node(&mut sim, 0.0, 0.0, 0.0);
    let b = sim.create_by_name("ns3::ConstantVelocityMobilityModel", &[]).unwrap();
    sim.get_mut::<ConstantVelocityMobilityModel>(b)
        .unwrap()
        .set_velocity(Time::ZERO, Vector::new(10.0, 0.0, 0.0));
    let seen = Rc::new(RefCell::new(Vec::new()));
    for s in [1, 10] {
        let seen = seen.clone();
        sim.schedule(Time::from_secs(s), move |sim| {
            let rx = calc_rx_power(sim, m, 0.0, a, b).unwrap();
            let d = propagation_delay(sim, delay, a, b).unwrap();
            seen.borrow_mut().push((rx, d));
        })
        .unwrap();
    }
    sim.run().unwrap();
    let seen = seen.borrow();
    // 10 m and 100 m away: 46.6777 + 30 dB and + 60 dB; 1 s and 10 s at 10 m/s.
    close(seen[0].0, -76.6777, 1e-9);
    close(seen[1].0, -106.6777, 1e-9);
    assert_eq!((seen[0].1, seen[1].1), (Time::from_secs(1), Time::from_secs(10)));
}
