//! The paper's modified Bézier curve with interest levels, sampled and parametrised by arc
//! length (spec §3.6 steps 3–5).
//!
//! Each point of a (sub-)plan becomes `max(1, interest)` consecutive *knots* `K_0 … K_r`; the
//! curve is `B(t) = Σ_i C(r, i) (1 − t)^(r − i) t^i K_i`, `t ∈ [0, 1]`, so a point with interest
//! `l` contributes `l` Bernstein terms and pulls the curve towards it, and the curve starts and
//! ends exactly at the first and last point.
//!
//! Numerics: up to [`Bernstein::DIRECT_DEGREE`] the weights are the products
//! `C(r, i) · t^i · (1 − t)^(r − i)` (binomials by the recurrence, powers by repeated
//! multiplication: no factor can overflow, and a factor that underflows belongs to a weight below
//! 1e-300 of the largest); above it they are computed in log space (log-binomials by the same
//! recurrence, shifted by their maximum before `exp`), so nothing overflows or underflows at any
//! degree: curves with thousands of knots evaluate as accurately as short ones (IoD-Sim's
//! factorials give NaN beyond 171 knots). Both are normalised by their sum.
//!
//! The curve is sampled at `t_j = j / N`, `N = ceil(1 / CurveStep)`, end point included, and a
//! position at travelled distance `D` is interpolated linearly along the chord that contains it
//! (IoD-Sim accumulates `t` in float32, never samples `t = 1` and snaps to the next sample;
//! [`Curve::reference`] and [`Curve::first_sample_beyond`] do the same for `ReferenceCompat`).

use super::flight_plan::InterestPoint;
use iodsim_core::attribute::Vector;
use std::cell::Cell;

/// The Bernstein basis of degree `r`, ready to evaluate at any `t`.
#[derive(Clone, Debug)]
pub struct Bernstein {
    ln_binomial: Vec<f64>,
    /// `C(r, i)`, for degrees up to [`Bernstein::DIRECT_DEGREE`].
    binomial: Vec<f64>,
}

impl Bernstein {
    /// The largest degree whose weights are computed as plain products (`C(64, 32)` ≈ 1.8e18).
    pub const DIRECT_DEGREE: usize = 64;

    /// The basis for `r + 1` knots.
    pub fn new(knots: usize) -> Bernstein {
        assert!(knots > 0, "a Bernstein basis needs at least one knot");
        let r = knots - 1;
        let mut ln_binomial = Vec::with_capacity(knots);
        let mut acc = 0.0;
        ln_binomial.push(acc);
        for i in 1..=r {
            acc += ((r - i + 1) as f64 / i as f64).ln();
            ln_binomial.push(acc);
        }
        let mut binomial = Vec::new();
        if r <= Self::DIRECT_DEGREE {
            binomial.push(1.0);
            for i in 1..=r {
                binomial.push(binomial[i - 1] * (r - i + 1) as f64 / i as f64);
            }
        }
        Bernstein { ln_binomial, binomial }
    }

    /// The weights `C(r, i) (1 − t)^(r − i) t^i` at `t ∈ [0, 1]` (they sum to 1), into `out`.
    pub fn weights(&self, t: f64, out: &mut Vec<f64>) {
        let n = self.ln_binomial.len();
        let r = n - 1;
        out.clear();
        out.resize(n, 0.0);
        if t <= 0.0 || r == 0 {
            out[0] = 1.0;
            return;
        }
        if t >= 1.0 {
            out[r] = 1.0;
            return;
        }
        if self.binomial.is_empty() {
            self.weights_from_logs(t.ln(), (-t).ln_1p(), 1.0, out);
        } else {
            self.weights_by_products(t, out);
        }
    }

    /// Fills `out` (already sized) with `C(r, i) t^i (1 − t)^(r − i)`, normalised to sum to 1.
    fn weights_by_products(&self, t: f64, out: &mut [f64]) {
        let mut power = 1.0;
        for (w, c) in out.iter_mut().zip(&self.binomial) {
            *w = c * power;
            power *= t;
        }
        let (s, mut power) = (1.0 - t, 1.0);
        let mut total = 0.0;
        for w in out.iter_mut().rev() {
            *w *= power;
            power *= s;
            total += *w;
        }
        for w in out.iter_mut() {
            *w /= total;
        }
    }

    /// The weights at the reference's float32 parameter `t` (`0 <= t < 1`), with `1 − t` computed
    /// in float32 and promoted, as IoD-Sim does (spec §3.6 step 3); into `out`. Like the
    /// reference's they are not normalised: they sum to `(float32(1 − t) + t)^r`, not exactly 1.
    pub fn weights_reference(&self, t: f32, out: &mut Vec<f64>) {
        let n = self.ln_binomial.len();
        out.clear();
        out.resize(n, 0.0);
        if t <= 0.0 || n == 1 {
            out[0] = 1.0;
            return;
        }
        if t >= 1.0 {
            out[n - 1] = 1.0;
            return;
        }
        let (t, one_minus_t) = (f64::from(t), f64::from(1.0 - t));
        let sum = ((n - 1) as f64 * (one_minus_t + t).ln()).exp();
        self.weights_from_logs(t.ln(), one_minus_t.ln(), sum, out);
    }

    /// Fills `out` (already sized) from `ln t` and `ln(1 − t)`: shifted by the largest term,
    /// exponentiated and scaled to sum to `sum`.
    fn weights_from_logs(&self, ln_t: f64, ln_1mt: f64, sum: f64, out: &mut [f64]) {
        let r = out.len() - 1;
        let mut max = f64::NEG_INFINITY;
        for (i, w) in out.iter_mut().enumerate() {
            *w = self.ln_binomial[i] + i as f64 * ln_t + (r - i) as f64 * ln_1mt;
            max = max.max(*w);
        }
        let mut total = 0.0;
        for w in out.iter_mut() {
            *w = (*w - max).exp();
            total += *w;
        }
        for w in out.iter_mut() {
            *w = *w / total * sum;
        }
    }
}

/// The knots of a sub-plan: each point repeated `max(1, interest)` times.
pub fn knots(points: &[InterestPoint]) -> Vec<Vector> {
    points.iter().flat_map(|p| std::iter::repeat_n(p.position, p.interest.max(1) as usize)).collect()
}

/// `B(t)` for the given knots (evaluated with [`Bernstein`]).
pub fn bezier(knots: &[Vector], t: f64) -> Vector {
    let basis = Bernstein::new(knots.len());
    let mut w = Vec::new();
    basis.weights(t, &mut w);
    combine(knots, &w)
}

fn combine(knots: &[Vector], weights: &[f64]) -> Vector {
    knots.iter().zip(weights).fold(Vector::zeros(), |acc, (k, w)| acc + k * *w)
}

/// A curve flight's path: samples of the Bézier curve with their cumulative chord length.
#[derive(Clone, Debug)]
pub struct Curve {
    samples: Vec<Vector>,
    cumulative: Vec<f64>,
    /// The chord [`Curve::at_distance`] found last: a flight asks for distances that grow, and
    /// mostly within a chord or the next, where a search of the whole table missed the cache.
    last_chord: Cell<usize>,
}

impl Curve {
    /// Samples the curve through `points` at parameter step `step` (`0 < step <= 1`).
    ///
    /// # Panics
    /// If `points` is empty or `step` is not in `(0, 1]` (the models check both first).
    pub fn new(points: &[InterestPoint], step: f64) -> Curve {
        assert!(!points.is_empty(), "a curve needs at least one point");
        assert!(step > 0.0 && step <= 1.0, "curve step {step} is not in (0, 1]");
        let knots = knots(points);
        let basis = Bernstein::new(knots.len());
        let n = (1.0 / step).ceil().max(1.0) as usize;
        let mut w = Vec::with_capacity(knots.len());
        let mut samples = Vec::with_capacity(n + 1);
        for j in 0..=n {
            basis.weights(j as f64 / n as f64, &mut w);
            samples.push(combine(&knots, &w));
        }
        // Exactly the end points, whatever the rounding of the weights.
        samples[0] = knots[0];
        samples[n] = knots[knots.len() - 1];
        Curve::from_samples(samples)
    }

    /// Samples the curve the way the reference does (`ReferenceCompat`, spec §3.6 step 4):
    /// `t_0 = 0`, `t_(j+1) = float32(t_j + float32(step))` while `t_j < 1`, so the end point
    /// `t = 1` is never sampled (step 0.001 gives 1001 samples, the last at t ≈ 0.9999907).
    ///
    /// # Panics
    /// As [`Curve::new`].
    pub fn reference(points: &[InterestPoint], step: f64) -> Curve {
        assert!(!points.is_empty(), "a curve needs at least one point");
        assert!(step > 0.0 && step <= 1.0, "curve step {step} is not in (0, 1]");
        let knots = knots(points);
        let basis = Bernstein::new(knots.len());
        let step = step as f32;
        let mut w = Vec::with_capacity(knots.len());
        let mut samples = Vec::new();
        let mut t = 0.0_f32;
        while t < 1.0 {
            basis.weights_reference(t, &mut w);
            samples.push(combine(&knots, &w));
            t += step;
        }
        samples[0] = knots[0];
        Curve::from_samples(samples)
    }

    fn from_samples(samples: Vec<Vector>) -> Curve {
        let mut cumulative = Vec::with_capacity(samples.len());
        let mut acc = 0.0;
        cumulative.push(acc);
        for pair in samples.windows(2) {
            acc += (pair[1] - pair[0]).norm();
            cumulative.push(acc);
        }
        Curve { samples, cumulative, last_chord: Cell::new(1) }
    }

    /// The reference's lookup (`ReferenceCompat`, spec §3.6 step 5): the index of the first
    /// sample whose cumulative distance is strictly greater than `d`, without interpolation;
    /// `None` when `d` reaches the length (the reference then keeps the previous position).
    pub fn first_sample_beyond(&self, d: f64) -> Option<usize> {
        let k = self.cumulative.partition_point(|c| *c <= d);
        (k < self.samples.len()).then_some(k)
    }

    /// Length (m) of the sampled curve (the polyline through the samples).
    pub fn length(&self) -> f64 {
        *self.cumulative.last().expect("a curve has samples")
    }

    /// The samples, from `t = 0` to `t = 1`.
    pub fn samples(&self) -> &[Vector] {
        &self.samples
    }

    /// The first point.
    pub fn start(&self) -> Vector {
        self.samples[0]
    }

    /// The last point.
    pub fn end(&self) -> Vector {
        self.samples[self.samples.len() - 1]
    }

    /// The index of the first cumulative distance strictly greater than `d` (the table's
    /// length if none): the last chord's end or the next when they are it, else by search.
    fn first_beyond(&self, d: f64) -> usize {
        let c = &self.cumulative;
        let k = self.last_chord.get();
        for k in [k, k + 1] {
            // Everything before k is at most d (the table does not decrease) and k is beyond.
            if k >= 1 && k < c.len() && c[k - 1] <= d && d < c[k] {
                return k;
            }
        }
        c.partition_point(|x| *x <= d)
    }

    /// Position at travelled distance `d` (clamped to `[0, length]`) and the unit direction of
    /// travel there (zero for a curve of zero length).
    pub fn at_distance(&self, d: f64) -> (Vector, Vector) {
        let len = self.length();
        if len <= 0.0 {
            return (self.start(), Vector::zeros());
        }
        // `ReferenceCompat` uses `first_sample_beyond` instead (no interpolation).
        let d = d.clamp(0.0, len);
        // The first sample strictly beyond d; the chord ending there has positive length.
        let k = self.first_beyond(d).clamp(1, self.samples.len() - 1);
        self.last_chord.set(k);
        let k = if self.cumulative[k] > self.cumulative[k - 1] {
            k
        } else {
            // d == len: the last chord with positive length.
            (1..self.samples.len()).rev().find(|&j| self.cumulative[j] > self.cumulative[j - 1]).unwrap_or(k)
        };
        let (a, b) = (self.samples[k - 1], self.samples[k]);
        let chord = self.cumulative[k] - self.cumulative[k - 1];
        let f = ((d - self.cumulative[k - 1]) / chord).clamp(0.0, 1.0);
        (a + (b - a) * f, (b - a) / chord)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mobility::test_util::assert_close;

    /// `C(n, k)` by the product formula, exact in f64 for the small n used here.
    fn binomial(n: u64, k: u64) -> f64 {
        (1..=k).fold(1.0, |acc, i| acc * (n - k + i) as f64 / i as f64)
    }

    /// The textbook formula, computed independently of the module.
    fn closed_form(knots: &[Vector], t: f64) -> Vector {
        let r = knots.len() as u64 - 1;
        knots.iter().enumerate().fold(Vector::zeros(), |acc, (i, k)| {
            let i = i as u64;
            acc + k * (binomial(r, i) * (1.0 - t).powi((r - i) as i32) * t.powi(i as i32))
        })
    }

    /// De Casteljau's algorithm: stable for any degree, a second independent reference.
    fn de_casteljau(knots: &[Vector], t: f64) -> Vector {
        let mut p = knots.to_vec();
        for n in (1..p.len()).rev() {
            for i in 0..n {
                p[i] = p[i] * (1.0 - t) + p[i + 1] * t;
            }
        }
        p[0]
    }

    fn pt(x: f64, y: f64, z: f64, interest: u32) -> InterestPoint {
        InterestPoint::new(Vector::new(x, y, z), interest)
    }

    proptest::proptest! {
        /// The remembered chord never changes the answer: distances in any order (forwards,
        /// backwards, jumps, both ends, repeated points) find the chord a full search finds.
        #[test]
        fn the_remembered_chord_finds_what_a_search_finds(
            ds in proptest::collection::vec(-10.0f64..200.0, 1..60),
            (start, step) in (0.0f64..150.0, 0.0f64..3.0),
            repeat_middle in proptest::bool::ANY,
        ) {
            let mid = if repeat_middle { 2 } else { 0 };
            let plan = [pt(0.0, 0.0, 0.0, 0), pt(30.0, 40.0, 0.0, mid), pt(80.0, 0.0, 10.0, 0)];
            let curve = Curve::new(&plan, 0.01);
            // A flight's steadily growing distances, chords' middles then their ends exactly, then
            // anything.
            let flight = (0..80).map(|i| start + step * f64::from(i));
            let ends: Vec<f64> =
                curve.cumulative.windows(2).step_by(7).flat_map(|w| [(w[0] + w[1]) / 2.0, w[1]]).collect();
            for d in flight.chain(ends).chain(ds).chain([0.0, curve.length(), curve.length() + 1.0]) {
                let searched = curve.cumulative.partition_point(|c| *c <= d);
                proptest::prop_assert_eq!(curve.first_beyond(d), searched, "d = {}", d);
                let _ = curve.at_distance(d);
            }
        }
    }

    #[test]
    fn points_equal_the_paper_formula() {
        let plan =
            [pt(0.0, 0.0, 0.0, 0), pt(10.0, 30.0, 5.0, 3), pt(40.0, -10.0, 20.0, 1), pt(50.0, 50.0, 10.0, 0)];
        let k = knots(&plan);
        assert_eq!(k.len(), 6);
        assert_eq!((k[1], k[3], k[4]), (plan[1].position, plan[1].position, plan[2].position));
        for t in [0.0, 0.1, 0.25, 0.5, 0.77, 0.9999, 1.0] {
            assert_close(bezier(&k, t), closed_form(&k, t), 1e-12);
        }
        // By hand at t = 1/2, r = 5: weights (1, 5, 10, 10, 5, 1) / 32.
        let by_hand = (k[0] + k[1] * 5.0 + k[2] * 10.0 + k[3] * 10.0 + k[4] * 5.0 + k[5]) / 32.0;
        assert_close(bezier(&k, 0.5), by_hand, 1e-12);
        assert_close(by_hand, Vector::new(15.625, 23.4375, 7.34375), 1e-12);
    }

    #[test]
    fn higher_interest_pulls_the_curve_closer() {
        let dist = |l| {
            let c =
                Curve::new(&[pt(0.0, 0.0, 0.0, 0), pt(50.0, 50.0, 0.0, l), pt(100.0, 0.0, 0.0, 0)], 0.001);
            c.samples()
                .iter()
                .map(|s| (s - Vector::new(50.0, 50.0, 0.0)).norm())
                .fold(f64::INFINITY, f64::min)
        };
        let d: Vec<f64> = [1, 2, 5, 20].map(dist).into();
        assert!(d.windows(2).all(|w| w[1] < w[0]), "{d:?}");
    }

    #[test]
    fn products_and_logs_give_the_same_weights_up_to_the_direct_degree() {
        for knots in 1..=Bernstein::DIRECT_DEGREE + 1 {
            let basis = Bernstein::new(knots);
            assert_eq!(basis.binomial.len(), knots, "products used at degree {}", knots - 1);
            for t in [1e-9, 1e-6, 0.001, 0.25, 0.5, 0.6180339887, 0.999, 1.0 - 1e-9] {
                let (mut by_products, mut by_logs) = (Vec::new(), vec![0.0; knots]);
                basis.weights(t, &mut by_products);
                basis.weights_from_logs(t.ln(), (-t).ln_1p(), 1.0, &mut by_logs);
                for (i, (a, b)) in by_products.iter().zip(&by_logs).enumerate() {
                    assert!(
                        (a - b).abs() <= 1e-13 * b.max(1e-3),
                        "r = {}, t = {t}, i = {i}: {a} vs {b}",
                        knots - 1
                    );
                }
                let sum: f64 = by_products.iter().sum();
                assert!((sum - 1.0).abs() < 1e-14, "{sum}");
            }
        }
        assert!(Bernstein::new(Bernstein::DIRECT_DEGREE + 2).binomial.is_empty(), "logs above");
    }

    #[test]
    fn hundreds_of_points_stay_finite_and_accurate() {
        // 600 points of interest 1..3: about 1200 knots, far beyond 170!.
        let plan: Vec<InterestPoint> = (0..600)
            .map(|i| {
                let a = i as f64 * 0.05;
                pt(100.0 * a.cos(), 100.0 * a.sin(), i as f64 * 0.1, 1 + i % 3)
            })
            .collect();
        let k = knots(&plan);
        assert!(k.len() > 1000);
        for t in [0.0, 1e-6, 0.001, 0.3, 0.5, 0.999, 1.0 - 1e-9, 1.0] {
            let b = bezier(&k, t);
            assert!(b.iter().all(|c| c.is_finite()), "t = {t}: {b:?}");
            assert_close(b, de_casteljau(&k, t), 1e-9);
        }
        let c = Curve::new(&plan, 0.001);
        assert_eq!(c.samples().len(), 1001);
        assert_eq!((c.start(), c.end()), (plan[0].position, plan[599].position));
        assert!(c.length().is_finite() && c.length() > 0.0);
    }

    #[test]
    fn samples_include_the_end_and_lookup_interpolates() {
        let c = Curve::new(&[pt(0.0, 0.0, 0.0, 0), pt(30.0, 40.0, 0.0, 0)], 0.1);
        assert_eq!(c.samples().len(), 11);
        assert!((c.length() - 50.0).abs() < 1e-12);
        let (p, dir) = c.at_distance(12.5);
        assert_close(p, Vector::new(7.5, 10.0, 0.0), 1e-12);
        assert_close(dir, Vector::new(0.6, 0.8, 0.0), 1e-12);
        let (p, dir) = c.at_distance(50.0);
        assert_eq!(p, Vector::new(30.0, 40.0, 0.0));
        assert_close(dir, Vector::new(0.6, 0.8, 0.0), 1e-12);
        assert_eq!(c.at_distance(-1.0).0, Vector::zeros());
        // A step that does not divide 1: uniform samples, end point still included.
        let c = Curve::new(&[pt(0.0, 0.0, 0.0, 0), pt(1.0, 0.0, 0.0, 0)], 0.3);
        assert_eq!(c.samples().len(), 5);
        assert_eq!(c.end(), Vector::new(1.0, 0.0, 0.0));
    }

    #[test]
    fn arc_length_converges_to_the_true_length() {
        // Quadratic Bézier (0,0) (1,2) (2,0): length by the closed form of the parabola.
        let c = Curve::new(&[pt(0.0, 0.0, 0.0, 0), pt(1.0, 2.0, 0.0, 1), pt(2.0, 0.0, 0.0, 0)], 0.001);
        // B(t) = (2t, 4t(1 - t)); |B'| = sqrt(4 + (4 - 8t)^2); length = ∫0^1 |B'| dt.
        let exact = {
            let f = |u: f64| (u * (1.0 + u * u).sqrt() + u.asinh()) / 2.0; // ∫ sqrt(1 + u^2)
                                                                           // u = (4 - 8t) / 2 = 2 - 4t, dt = -du / 4, |B'| = 2 sqrt(1 + u^2).
            2.0 * (f(2.0) - f(-2.0)) / 4.0
        };
        assert!((c.length() - exact).abs() < 1e-5 * exact, "{} vs {exact}", c.length());
    }

    #[test]
    fn reference_sampling_accumulates_float32_and_never_reaches_the_end() {
        let line = [pt(0.0, 0.0, 0.0, 0), pt(100.0, 0.0, 0.0, 0)];
        // Spec §3.6 step 4: 1001, 101 and 10 samples; the last t just below 1 (or 0.9000001).
        assert_eq!(Curve::reference(&line, 0.001).samples().len(), 1001);
        assert_eq!(Curve::reference(&line, 0.01).samples().len(), 101);
        let c = Curve::reference(&line, 0.1);
        assert_eq!(c.samples().len(), 10);
        assert!((c.end().x - 100.0 * 0.900_000_1).abs() < 1e-4, "{:?}", c.end());
        let c = Curve::reference(&line, 0.001);
        let last_t = f64::from((0..1000).fold(0.0_f32, |t, _| t + 0.001));
        assert!(last_t < 1.0 && (last_t - 0.999_990_7).abs() < 1e-7, "{last_t}");
        assert!((c.end().x - 100.0 * last_t).abs() < 1e-9 && c.length() < 100.0);
        assert_eq!(c.start(), Vector::zeros());
    }

    #[test]
    fn reference_weights_are_the_float32_bernstein_terms() {
        let k = knots(&[pt(0.0, 0.0, 0.0, 0), pt(10.0, 30.0, 5.0, 3), pt(50.0, 50.0, 10.0, 0)]);
        let basis = Bernstein::new(k.len());
        let mut w = Vec::new();
        for t in [0.1_f32, 0.3, 0.77, 0.999_99] {
            basis.weights_reference(t, &mut w);
            let (tt, u) = (f64::from(t), f64::from(1.0 - t));
            let r = k.len() as u64 - 1;
            for (i, wi) in w.iter().enumerate() {
                let i = i as u64;
                let expected = binomial(r, i) * u.powi((r - i) as i32) * tt.powi(i as i32);
                assert!((wi - expected).abs() <= 1e-14, "t {t}, i {i}: {wi} vs {expected}");
            }
        }
    }

    #[test]
    fn reference_lookup_is_the_first_sample_strictly_beyond() {
        let c = Curve::reference(&[pt(0.0, 0.0, 0.0, 0), pt(1.0, 0.0, 0.0, 0)], 0.25);
        assert_eq!(c.samples().len(), 4); // t = 0, 0.25, 0.5, 0.75
        assert_eq!(c.first_sample_beyond(0.0), Some(1), "D = 0 already returns sample 1");
        assert_eq!(c.first_sample_beyond(0.25), Some(2));
        assert_eq!(c.first_sample_beyond(0.3), Some(2));
        assert_eq!(c.first_sample_beyond(0.7499), Some(3));
        assert_eq!(c.first_sample_beyond(0.75), None);
        assert_eq!(c.first_sample_beyond(5.0), None);
    }
}
