//! ns-3's random-variable types as one [`Distribution`] enum, and [`RandomVariable`], a
//! distribution bound to its own [`RngStream`] with the per-object state ns-3 keeps.
//!
//! Every sampling algorithm draws the same uniforms, in the same order, and combines them
//! with the same floating-point operations as ns-3.37's `ns3::*RandomVariable` classes, so
//! the same seed, run and stream give ns-3's numbers (the tests compare with ns-3.37).
//! Antithetic variables use `1 - u` for every uniform `u`, as ns-3 does.

use super::stream::RngStream;

/// ns-3's `NormalRandomVariable::INFINITE_VALUE`, the default `Bound` of a normal variable.
pub const NORMAL_INFINITE_BOUND: f64 = 1e307;

/// Zipf variables with at most this many values cache their cumulative probabilities;
/// larger ones recompute them on each draw, as ns-3 does (bounding memory at 512 KiB).
const ZIPF_TABLE_MAX: u32 = 1 << 16;

/// An ns-3 random-variable type with its attributes (same names, same meaning).
///
/// The variants mirror `ns3::UniformRandomVariable` (`Min`, `Max`),
/// `ns3::ExponentialRandomVariable` (`Mean`, `Bound`), `ns3::NormalRandomVariable`
/// (`Mean`, `Variance`, `Bound`) and so on; [`defaults_for`] gives ns-3's defaults.
/// A `bound` of 0 means "unbounded" for Exponential, Weibull, Pareto and Laplace; values
/// beyond a non-zero bound are redrawn. The Normal bound limits `|x - mean|` and redraws too.
#[derive(Clone, Debug, PartialEq)]
#[allow(missing_docs)] // fields are the ns-3 attributes named above
pub enum Distribution {
    /// Uniform on `[min, max)`.
    Uniform { min: f64, max: f64 },
    /// Always `constant`; draws nothing from the stream.
    Constant { constant: f64 },
    /// `min, min+increment, ...` each repeated `consecutive` times, wrapping to
    /// `min + (current - max)` once `current >= max`. ns-3's `Increment` is itself a random
    /// variable; here it is a constant. Draws nothing from the stream.
    Sequential { min: f64, max: f64, increment: f64, consecutive: u32 },
    /// Exponential with the given `mean` (not rate), `-mean * ln(u)`.
    Exponential { mean: f64, bound: f64 },
    /// Normal by the polar method; the second value of each pair is cached for the next
    /// call. `variance` is sigma squared; `bound` limits `|x - mean|`.
    Normal { mean: f64, variance: f64, bound: f64 },
    /// `exp(mu + sigma * N(0,1))`, the normal drawn by the polar method (first value only).
    LogNormal { mu: f64, sigma: f64 },
    /// Gamma with shape `alpha` and scale `beta` (mean `alpha * beta`), Marsaglia–Tsang.
    Gamma { alpha: f64, beta: f64 },
    /// Sum of `k` exponentials of mean `lambda` (ns-3's `Lambda` is a scale, mean `k*lambda`).
    Erlang { k: u32, lambda: f64 },
    /// Triangular on `[min, max]` whose mode is `3*mean - min - max`.
    Triangular { mean: f64, min: f64, max: f64 },
    /// Weibull, `scale * (-ln u)^(1/shape)`.
    Weibull { scale: f64, shape: f64, bound: f64 },
    /// Pareto, `scale / u^(1/shape)`; values are at least `scale`.
    Pareto { scale: f64, shape: f64, bound: f64 },
    /// Zipf on `1..=n` with `P(i)` proportional to `i^-alpha`.
    Zipf { n: u32, alpha: f64 },
    /// Zeta (unbounded Zipf) on `1, 2, ...` with exponent `alpha > 1`.
    Zeta { alpha: f64 },
    /// Cycles through `values` in order; draws nothing from the stream.
    Deterministic { values: Vec<f64> },
    /// Inverse-CDF sampling of `points = [(value, cdf), ...]`: a uniform `u` at or below
    /// the first cdf gives the first value, at or above the last cdf the last value;
    /// otherwise the first point whose cdf exceeds `u` (or, with `interpolate`, the linear
    /// interpolation between it and the point before).
    Empirical { points: Vec<(f64, f64)> /* (value, cdf) */, interpolate: bool },
    /// 1 with `probability`, else 0 (`ns3::BernoulliRandomVariable`, post-3.37).
    Bernoulli { probability: f64 },
    /// Number of successes in `trials` Bernoulli draws (`ns3::BinomialRandomVariable`, post-3.37).
    Binomial { trials: u32, probability: f64 },
    /// Laplace with `location` and `scale`; `bound` limits `|x - location|` (post-3.37
    /// `ns3::LaplacianRandomVariable`).
    Laplace { location: f64, scale: f64, bound: f64 },
    /// Beta(`alpha`, `beta`) as `X / (X + Y)` with `X ~ Gamma(alpha, 1)`, `Y ~ Gamma(beta, 1)`
    /// drawn by the Gamma algorithm above. Not an ns-3 type: an iodsim extension.
    Beta { alpha: f64, beta: f64 },
}

/// ns-3's default attributes for an ns-3 type name, e.g. `"ns3::UniformRandomVariable"`
/// gives `Uniform { min: 0.0, max: 1.0 }`.
///
/// Deterministic and Empirical default to no values, as in ns-3, and so do not validate
/// until values are given. `"ns3::BetaRandomVariable"` (an iodsim extension) gives
/// `Beta { alpha: 1.0, beta: 1.0 }`.
// ns-3's Zeta default Alpha is the literal 3.14, not pi.
#[allow(clippy::approx_constant)]
pub fn defaults_for(ns3_name: &str) -> Option<Distribution> {
    use Distribution::*;
    let name = ns3_name.strip_prefix("ns3::")?;
    let dist = match name {
        "UniformRandomVariable" => Uniform { min: 0.0, max: 1.0 },
        "ConstantRandomVariable" => Constant { constant: 0.0 },
        "SequentialRandomVariable" => Sequential { min: 0.0, max: 0.0, increment: 1.0, consecutive: 1 },
        "ExponentialRandomVariable" => Exponential { mean: 1.0, bound: 0.0 },
        "NormalRandomVariable" => Normal { mean: 0.0, variance: 1.0, bound: NORMAL_INFINITE_BOUND },
        "LogNormalRandomVariable" => LogNormal { mu: 0.0, sigma: 1.0 },
        "GammaRandomVariable" => Gamma { alpha: 1.0, beta: 1.0 },
        "ErlangRandomVariable" => Erlang { k: 1, lambda: 1.0 },
        "TriangularRandomVariable" => Triangular { mean: 0.5, min: 0.0, max: 1.0 },
        "WeibullRandomVariable" => Weibull { scale: 1.0, shape: 1.0, bound: 0.0 },
        "ParetoRandomVariable" => Pareto { scale: 1.0, shape: 2.0, bound: 0.0 },
        "ZipfRandomVariable" => Zipf { n: 1, alpha: 0.0 },
        "ZetaRandomVariable" => Zeta { alpha: 3.14 },
        "DeterministicRandomVariable" => Deterministic { values: Vec::new() },
        "EmpiricalRandomVariable" => Empirical { points: Vec::new(), interpolate: false },
        "BernoulliRandomVariable" => Bernoulli { probability: 0.5 },
        "BinomialRandomVariable" => Binomial { trials: 10, probability: 0.5 },
        "LaplacianRandomVariable" => Laplace { location: 0.0, scale: 1.0, bound: 0.0 },
        "BetaRandomVariable" => Beta { alpha: 1.0, beta: 1.0 },
        _ => return None,
    };
    Some(dist)
}

impl Distribution {
    /// The ns-3 type name of this distribution (the inverse of [`defaults_for`]).
    pub fn ns3_type_name(&self) -> &'static str {
        use Distribution::*;
        match self {
            Uniform { .. } => "ns3::UniformRandomVariable",
            Constant { .. } => "ns3::ConstantRandomVariable",
            Sequential { .. } => "ns3::SequentialRandomVariable",
            Exponential { .. } => "ns3::ExponentialRandomVariable",
            Normal { .. } => "ns3::NormalRandomVariable",
            LogNormal { .. } => "ns3::LogNormalRandomVariable",
            Gamma { .. } => "ns3::GammaRandomVariable",
            Erlang { .. } => "ns3::ErlangRandomVariable",
            Triangular { .. } => "ns3::TriangularRandomVariable",
            Weibull { .. } => "ns3::WeibullRandomVariable",
            Pareto { .. } => "ns3::ParetoRandomVariable",
            Zipf { .. } => "ns3::ZipfRandomVariable",
            Zeta { .. } => "ns3::ZetaRandomVariable",
            Deterministic { .. } => "ns3::DeterministicRandomVariable",
            Empirical { .. } => "ns3::EmpiricalRandomVariable",
            Bernoulli { .. } => "ns3::BernoulliRandomVariable",
            Binomial { .. } => "ns3::BinomialRandomVariable",
            Laplace { .. } => "ns3::LaplacianRandomVariable",
            Beta { .. } => "ns3::BetaRandomVariable",
        }
    }

    /// Checks parameters (min <= max, variance >= 0, k >= 1, cdf non-decreasing ending at 1, ...)
    /// and returns a message saying which parameter is wrong and why.
    ///
    /// A valid distribution never makes [`RandomVariable::value`] loop forever or divide
    /// by zero: e.g. a Pareto bound must be at least the scale, a Normal bound positive.
    pub fn validate(&self) -> Result<(), String> {
        use Distribution::*;
        let name = self.ns3_type_name();
        let check = |result: Result<(), String>| result.map_err(|e| format!("{name}: {e}"));
        check(match self {
            Uniform { min, max } => ordered("Min", *min, "Max", *max),
            Constant { constant } => finite("Constant", *constant),
            Sequential { min, max, increment, consecutive } => {
                validate_sequential(*min, *max, *increment, *consecutive)
            }
            Exponential { mean, bound } => positive("Mean", *mean).and(bound_ok(*bound)),
            Normal { mean, variance, bound } => validate_normal(*mean, *variance, *bound),
            LogNormal { mu, sigma } => finite("Mu", *mu).and(non_negative("Sigma", *sigma)),
            Gamma { alpha, beta } | Beta { alpha, beta } => {
                positive("Alpha", *alpha).and(positive("Beta", *beta))
            }
            Erlang { k, lambda } => at_least_one("K", *k).and(positive("Lambda", *lambda)),
            Triangular { mean, min, max } => validate_triangular(*mean, *min, *max),
            Weibull { scale, shape, bound } => {
                positive("Scale", *scale).and(positive("Shape", *shape)).and(bound_ok(*bound))
            }
            Pareto { scale, shape, bound } => validate_pareto(*scale, *shape, *bound),
            Zipf { n, alpha } => at_least_one("N", *n).and(finite("Alpha", *alpha)),
            Zeta { alpha } => validate_zeta(*alpha),
            Deterministic { values } => validate_deterministic(values),
            Empirical { points, .. } => validate_empirical(points),
            Bernoulli { probability } | Binomial { probability, .. } => {
                unit_interval("Probability", *probability)
            }
            Laplace { location, scale, bound } => {
                finite("Location", *location).and(positive("Scale", *scale)).and(bound_ok(*bound))
            }
        })
    }
}

fn finite(name: &str, value: f64) -> Result<(), String> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(format!("{name} ({value}) must be a finite number"))
    }
}

fn positive(name: &str, value: f64) -> Result<(), String> {
    finite(name, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(format!("{name} ({value}) must be greater than 0"))
    }
}

fn non_negative(name: &str, value: f64) -> Result<(), String> {
    finite(name, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(format!("{name} ({value}) must not be negative"))
    }
}

fn unit_interval(name: &str, value: f64) -> Result<(), String> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(format!("{name} ({value}) must be in [0, 1]"))
    }
}

fn at_least_one(name: &str, value: u32) -> Result<(), String> {
    if value >= 1 {
        Ok(())
    } else {
        Err(format!("{name} must be at least 1"))
    }
}

fn ordered(low_name: &str, low: f64, high_name: &str, high: f64) -> Result<(), String> {
    finite(low_name, low)?;
    finite(high_name, high)?;
    if low <= high {
        Ok(())
    } else {
        Err(format!("{low_name} ({low}) must not be greater than {high_name} ({high})"))
    }
}

/// 0 means unbounded; +infinity is accepted as "unbounded" too.
fn bound_ok(bound: f64) -> Result<(), String> {
    if bound >= 0.0 {
        Ok(())
    } else {
        Err(format!("Bound ({bound}) must be 0 (unbounded) or positive"))
    }
}

fn validate_sequential(min: f64, max: f64, increment: f64, consecutive: u32) -> Result<(), String> {
    ordered("Min", min, "Max", max)?;
    finite("Increment", increment)?;
    at_least_one("Consecutive", consecutive)
}

fn validate_normal(mean: f64, variance: f64, bound: f64) -> Result<(), String> {
    finite("Mean", mean)?;
    non_negative("Variance", variance)?;
    // A zero bound would reject every draw unless the variance is zero too.
    if bound > 0.0 || (bound == 0.0 && variance == 0.0) {
        Ok(())
    } else {
        Err(format!("Bound ({bound}) must be positive: it limits |value - Mean|"))
    }
}

fn validate_triangular(mean: f64, min: f64, max: f64) -> Result<(), String> {
    finite("Mean", mean)?;
    ordered("Min", min, "Max", max)?;
    if min == max {
        return Err(format!("Min ({min}) must be less than Max ({max})"));
    }
    let mode = 3.0 * mean - min - max;
    if (min..=max).contains(&mode) {
        Ok(())
    } else {
        Err(format!("Mean ({mean}) gives mode 3*Mean-Min-Max = {mode}, outside [Min, Max] = [{min}, {max}]"))
    }
}

fn validate_pareto(scale: f64, shape: f64, bound: f64) -> Result<(), String> {
    positive("Scale", scale)?;
    positive("Shape", shape)?;
    bound_ok(bound)?;
    // Every Pareto value is at least `scale`: a smaller bound would reject them all.
    if bound != 0.0 && bound < scale {
        return Err(format!("Bound ({bound}) must be 0 (unbounded) or at least Scale ({scale})"));
    }
    Ok(())
}

fn validate_zeta(alpha: f64) -> Result<(), String> {
    finite("Alpha", alpha)?;
    if alpha > 1.0 {
        Ok(())
    } else {
        Err(format!("Alpha ({alpha}) must be greater than 1"))
    }
}

fn validate_deterministic(values: &[f64]) -> Result<(), String> {
    if values.is_empty() {
        return Err("the value array is empty".to_string());
    }
    Ok(())
}

fn validate_empirical(points: &[(f64, f64)]) -> Result<(), String> {
    let Some(&(_, last_cdf)) = points.last() else {
        return Err("the CDF has no points".to_string());
    };
    for (i, &(value, cdf)) in points.iter().enumerate() {
        finite(&format!("point {i} value"), value)?;
        unit_interval(&format!("point {i} cdf"), cdf)?;
    }
    for (i, pair) in points.windows(2).enumerate() {
        let ((v0, c0), (v1, c1)) = (pair[0], pair[1]);
        if c1 < c0 {
            return Err(format!("cdf must be non-decreasing: point {} has cdf {c1} after {c0}", i + 1));
        }
        if v1 < v0 {
            return Err(format!("values must be non-decreasing: point {} has value {v1} after {v0}", i + 1));
        }
    }
    if last_cdf != 1.0 {
        return Err(format!("the last cdf ({last_cdf}) must be 1"));
    }
    Ok(())
}

/// A distribution bound to its own stream, with the per-variable state ns-3 keeps
/// (cached second normal of the polar method, sequential counters, deterministic index).
#[derive(Clone, Debug)]
pub struct RandomVariable {
    dist: Distribution,
    sampler: Sampler,
}

impl RandomVariable {
    /// Binds `dist` to `stream`; `antithetic` makes every uniform `u` into `1 - u`.
    ///
    /// `dist` should have passed [`Distribution::validate`]; sampling assumes it has.
    pub fn new(dist: Distribution, stream: RngStream, antithetic: bool) -> RandomVariable {
        RandomVariable { dist, sampler: Sampler { rng: stream, antithetic, state: State::default() } }
    }

    /// The distribution this variable samples.
    pub fn distribution(&self) -> &Distribution {
        &self.dist
    }

    /// The variable's generator, at its current position.
    pub fn stream(&self) -> &RngStream {
        &self.sampler.rng
    }

    /// Whether the variable draws antithetic values (ns-3's `Antithetic` attribute).
    pub fn is_antithetic(&self) -> bool {
        self.sampler.antithetic
    }

    /// Next value, with ns-3's algorithm for that distribution (same draws from the stream, same
    /// order, antithetic = use 1-u), so that the same seed/run/stream gives ns-3's numbers.
    pub fn value(&mut self) -> f64 {
        use Distribution::*;
        let s = &mut self.sampler;
        match &self.dist {
            Uniform { min, max } => s.uniform(*min, *max),
            Constant { constant } => *constant,
            Sequential { min, max, increment, consecutive } => {
                s.sequential(*min, *max, *increment, *consecutive)
            }
            Exponential { mean, bound } => s.exponential(*mean, *bound),
            Normal { mean, variance, bound } => s.normal(*mean, *variance, *bound),
            LogNormal { mu, sigma } => s.log_normal(*mu, *sigma),
            Gamma { alpha, beta } => s.gamma(*alpha, *beta),
            Erlang { k, lambda } => s.erlang(*k, *lambda),
            Triangular { mean, min, max } => s.triangular(*mean, *min, *max),
            Weibull { scale, shape, bound } => s.weibull(*scale, *shape, *bound),
            Pareto { scale, shape, bound } => s.pareto(*scale, *shape, *bound),
            Zipf { n, alpha } => s.zipf(*n, *alpha),
            Zeta { alpha } => s.zeta(*alpha),
            Deterministic { values } => s.deterministic(values),
            Empirical { points, interpolate } => s.empirical(points, *interpolate),
            Bernoulli { probability } => s.bernoulli(*probability),
            Binomial { trials, probability } => s.binomial(*trials, *probability),
            Laplace { location, scale, bound } => s.laplace(*location, *scale, *bound),
            Beta { alpha, beta } => s.beta(*alpha, *beta),
        }
    }

    /// A Gamma(`alpha`, `beta`) value drawn with this variable's stream and state, whatever its
    /// own parameters (ns-3's `GammaRandomVariable::GetValue(alpha, beta)`, which keeps the
    /// variable's cached normal from call to call).
    pub fn gamma(&mut self, alpha: f64, beta: f64) -> f64 {
        self.sampler.gamma(alpha, beta)
    }

    /// An Erlang(`k`, `lambda`) value drawn with this variable's stream (ns-3's
    /// `ErlangRandomVariable::GetValue(k, lambda)`).
    pub fn erlang(&mut self, k: u32, lambda: f64) -> f64 {
        self.sampler.erlang(k, lambda)
    }

    /// ns-3 GetInteger: value() truncated to u32 (or the distribution's integer form where ns-3 has one).
    ///
    /// Uniform's integer form is ns-3's: a value of Uniform(min, max + 1) truncated, so
    /// `Min = 0, Max = 10` gives 0..=10. Truncation saturates: negative values give 0 and
    /// values above `u32::MAX` give `u32::MAX` (C++'s cast is undefined there).
    pub fn integer(&mut self) -> u32 {
        match self.dist {
            Distribution::Uniform { min, max } => self.sampler.uniform(min, max + 1.0) as u32,
            _ => self.value() as u32,
        }
    }
}

/// The stream, the antithetic flag and the mutable per-variable state: everything the
/// sampling algorithms touch, kept apart from the distribution so that both can be
/// borrowed at once.
#[derive(Clone, Debug)]
struct Sampler {
    rng: RngStream,
    antithetic: bool,
    state: State,
}

/// Per-variable state, as ns-3 keeps it in each random-variable object.
#[derive(Clone, Debug, Default)]
struct State {
    /// Second value of the last polar-method pair, not yet returned (Normal, Gamma, Beta).
    cached_normal: Option<PolarPair>,
    /// Sequential: current value and how many times it has been returned.
    sequential: Option<SequentialState>,
    /// Deterministic: index of the next value.
    next_index: usize,
    /// Zipf: normalisation and cumulative probabilities, computed on first use.
    zipf: Option<ZipfTable>,
}

/// ns-3 caches `v2` and `y = sqrt(-2 ln w / w)` and rebuilds `mean + v2*y*sqrt(variance)`.
#[derive(Clone, Copy, Debug)]
struct PolarPair {
    v2: f64,
    y: f64,
}

#[derive(Clone, Copy, Debug)]
struct SequentialState {
    current: f64,
    repeats: u32,
}

#[derive(Clone, Debug)]
struct ZipfTable {
    /// `1 / sum(i^-alpha)`.
    c: f64,
    /// Running sums of `c / i^alpha`, accumulated in ns-3's order; empty when `n` is
    /// above [`ZIPF_TABLE_MAX`].
    cumulative: Vec<f64>,
}

impl Sampler {
    /// Next uniform in (0, 1), antithetic if asked.
    fn u01(&mut self) -> f64 {
        let u = self.rng.rand_u01();
        if self.antithetic {
            1.0 - u
        } else {
            u
        }
    }

    /// ns-3 reflects the scaled value (`min + (max - v)`) rather than the uniform; the
    /// two differ in the last bits, so the reflection is kept.
    fn uniform(&mut self, min: f64, max: f64) -> f64 {
        let v = min + self.rng.rand_u01() * (max - min);
        if self.antithetic {
            min + (max - v)
        } else {
            v
        }
    }

    fn sequential(&mut self, min: f64, max: f64, increment: f64, consecutive: u32) -> f64 {
        let seq = self.state.sequential.get_or_insert(SequentialState { current: min, repeats: 0 });
        let value = seq.current;
        seq.repeats = seq.repeats.wrapping_add(1);
        if seq.repeats == consecutive {
            seq.repeats = 0;
            seq.current += increment;
            if seq.current >= max {
                seq.current = min + (seq.current - max);
            }
        }
        value
    }

    /// Redraws values above a non-zero `bound`.
    fn exponential(&mut self, mean: f64, bound: f64) -> f64 {
        loop {
            let r = -mean * self.u01().ln();
            if bound == 0.0 || r <= bound {
                return r;
            }
        }
    }

    fn weibull(&mut self, scale: f64, shape: f64, bound: f64) -> f64 {
        let exponent = 1.0 / shape;
        loop {
            let r = scale * (-self.u01().ln()).powf(exponent);
            if bound == 0.0 || r <= bound {
                return r;
            }
        }
    }

    fn pareto(&mut self, scale: f64, shape: f64, bound: f64) -> f64 {
        loop {
            let r = scale * (1.0 / self.u01().powf(1.0 / shape));
            if bound == 0.0 || r <= bound {
                return r;
            }
        }
    }

    /// Polar method (Law, "Simulation Modeling and Analysis"): returns the first value of
    /// an accepted pair and caches the second; a cached value outside `bound` is dropped.
    fn normal(&mut self, mean: f64, variance: f64, bound: f64) -> f64 {
        if let Some(pair) = self.state.cached_normal.take() {
            let x2 = mean + pair.v2 * pair.y * variance.sqrt();
            if (x2 - mean).abs() <= bound {
                return x2;
            }
        }
        loop {
            let v1 = 2.0 * self.u01() - 1.0;
            let v2 = 2.0 * self.u01() - 1.0;
            let w = v1 * v1 + v2 * v2;
            if w > 1.0 {
                continue;
            }
            let y = ((-2.0 * w.ln()) / w).sqrt();
            let x1 = mean + v1 * y * variance.sqrt();
            if (x1 - mean).abs() <= bound {
                self.state.cached_normal = Some(PolarPair { v2, y });
                return x1;
            }
            let x2 = mean + v2 * y * variance.sqrt();
            if (x2 - mean).abs() <= bound {
                return x2;
            }
        }
    }

    /// ns-3.37's log-normal runs its own polar loop (also rejecting `r2 == 0`) and uses
    /// only the first value of each pair: nothing is cached.
    fn log_normal(&mut self, mu: f64, sigma: f64) -> f64 {
        let (v1, r2) = loop {
            let v1 = -1.0 + 2.0 * self.u01();
            let v2 = -1.0 + 2.0 * self.u01();
            let r2 = v1 * v1 + v2 * v2;
            if r2 <= 1.0 && r2 != 0.0 {
                break (v1, r2);
            }
        };
        let normal = v1 * (-2.0 * r2.ln() / r2).sqrt();
        (sigma * normal + mu).exp()
    }

    /// Marsaglia & Tsang (ACM TOMS 26(3), 2000) with the variable's own cached normals;
    /// `alpha < 1` draws `u` first and returns `Gamma(1 + alpha) * u^(1/alpha)`.
    fn gamma(&mut self, alpha: f64, beta: f64) -> f64 {
        if alpha < 1.0 {
            let u = self.u01();
            return self.gamma(1.0 + alpha, beta) * u.powf(1.0 / alpha);
        }
        let d = alpha - 1.0 / 3.0;
        let c = (1.0 / 3.0) / d.sqrt();
        loop {
            let (x, v) = loop {
                let x = self.normal(0.0, 1.0, NORMAL_INFINITE_BOUND);
                let v = 1.0 + c * x;
                if v > 0.0 {
                    break (x, v);
                }
            };
            let v = v * v * v;
            let u = self.u01();
            if u < 1.0 - 0.0331 * x * x * x * x || u.ln() < 0.5 * x * x + d * (1.0 - v + v.ln()) {
                return beta * d * v;
            }
        }
    }

    fn erlang(&mut self, k: u32, lambda: f64) -> f64 {
        let mut sum = 0.0;
        for _ in 0..k {
            sum += self.exponential(lambda, 0.0);
        }
        sum
    }

    /// Inverse CDF of the triangular distribution.
    fn triangular(&mut self, mean: f64, min: f64, max: f64) -> f64 {
        let mode = 3.0 * mean - min - max;
        let u = self.u01();
        if u <= (mode - min) / (max - min) {
            min + (u * (max - min) * (mode - min)).sqrt()
        } else {
            max - ((1.0 - u) * (max - min) * (max - mode)).sqrt()
        }
    }

    /// Inverse CDF by linear search, as ns-3; 0 if rounding leaves the total below `u`.
    fn zipf(&mut self, n: u32, alpha: f64) -> f64 {
        let u = self.u01();
        let table = self.state.zipf.get_or_insert_with(|| ZipfTable::new(n, alpha));
        table.sample(n, alpha, u)
    }

    /// Devroye's rejection method ("Non-Uniform Random Variate Generation", X.6.1).
    fn zeta(&mut self, alpha: f64) -> f64 {
        let b = 2f64.powf(alpha - 1.0);
        loop {
            let u = self.u01();
            let v = self.u01();
            let x = u.powf(-1.0 / (alpha - 1.0)).floor();
            let t = (1.0 + 1.0 / x).powf(alpha - 1.0);
            let test = v * x * (t - 1.0) / (b - 1.0);
            if test <= t / b {
                return x;
            }
        }
    }

    fn deterministic(&mut self, values: &[f64]) -> f64 {
        let index = self.state.next_index % values.len();
        self.state.next_index = index + 1;
        values[index]
    }

    fn empirical(&mut self, points: &[(f64, f64)], interpolate: bool) -> f64 {
        let r = self.u01();
        let (first, last) = (points[0], points[points.len() - 1]);
        if r <= first.1 {
            return first.0;
        }
        if r >= last.1 {
            return last.0;
        }
        // First point whose cdf exceeds r; it exists and is not the first point.
        let upper = points.partition_point(|&(_, cdf)| cdf <= r);
        let (v2, c2) = points[upper];
        if !interpolate {
            return v2;
        }
        let (v1, c1) = points[upper - 1];
        v1 + ((v2 - v1) / (c2 - c1)) * (r - c1)
    }

    fn bernoulli(&mut self, probability: f64) -> f64 {
        if self.u01() <= probability {
            1.0
        } else {
            0.0
        }
    }

    fn binomial(&mut self, trials: u32, probability: f64) -> f64 {
        let mut successes = 0.0;
        for _ in 0..trials {
            successes += self.bernoulli(probability);
        }
        successes
    }

    /// Inverse CDF of the Laplace distribution on `v = u - 0.5`. The antithetic uniform is
    /// flipped before centring (ns-3-dev flips `v` itself, which yields NaN).
    fn laplace(&mut self, location: f64, scale: f64, bound: f64) -> f64 {
        loop {
            let v = self.u01() - 0.5;
            let sign = if v > 0.0 {
                1.0
            } else if v < 0.0 {
                -1.0
            } else {
                0.0
            };
            let r = location - (scale * sign * (1.0 - (2.0 * v.abs())).ln());
            if bound == 0.0 || (r - location).abs() <= bound {
                return r;
            }
        }
    }

    fn beta(&mut self, alpha: f64, beta: f64) -> f64 {
        let x = self.gamma(alpha, 1.0);
        let y = self.gamma(beta, 1.0);
        x / (x + y)
    }
}

impl ZipfTable {
    fn new(n: u32, alpha: f64) -> ZipfTable {
        let mut total = 0.0;
        for i in 1..=n {
            total += 1.0 / f64::from(i).powf(alpha);
        }
        let c = 1.0 / total;
        let mut cumulative = Vec::new();
        if n <= ZIPF_TABLE_MAX {
            let mut sum = 0.0;
            cumulative = (1..=n)
                .map(|i| {
                    sum += c / f64::from(i).powf(alpha);
                    sum
                })
                .collect();
        }
        ZipfTable { c, cumulative }
    }

    /// The smallest `i` whose cumulative probability exceeds `u`, or 0 if none does.
    fn sample(&self, n: u32, alpha: f64, u: f64) -> f64 {
        if self.cumulative.is_empty() {
            return zipf_scan(self.c, n, alpha, u);
        }
        let index = self.cumulative.partition_point(|&p| p <= u);
        if index < self.cumulative.len() {
            (index + 1) as f64
        } else {
            0.0
        }
    }
}

/// The running sums recomputed on the fly, for `n` too large to tabulate.
fn zipf_scan(c: f64, n: u32, alpha: f64, u: f64) -> f64 {
    let mut sum = 0.0;
    for i in 1..=n {
        sum += c / f64::from(i).powf(alpha);
        if sum > u {
            return f64::from(i);
        }
    }
    0.0
}

// Reference values are kept exactly as printed (17 significant digits).
#[allow(clippy::excessive_precision)]
#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::stream::explicit_stream_index;
    use proptest::prelude::*;
    use Distribution::*;

    /// A variable on ns-3's explicit stream `stream` (attribute `Stream = stream`).
    fn explicit(dist: Distribution, seed: u32, run: u64, stream: i64, anti: bool) -> RandomVariable {
        assert_eq!(dist.validate(), Ok(()), "{dist:?}");
        let rng = RngStream::new(seed, explicit_stream_index(stream), run);
        RandomVariable::new(dist, rng, anti)
    }

    /// Seed 1, run 1 (ns-3's defaults), explicit stream.
    fn default_run(dist: Distribution, stream: i64, anti: bool) -> RandomVariable {
        explicit(dist, 1, 1, stream, anti)
    }

    #[test]
    fn gamma_and_erlang_with_call_parameters_keep_the_variables_state() {
        // Drawing Gamma(a, b) through any variable is drawing from a Gamma(a, b) variable on
        // the same stream: the cached second normal carries over from call to call.
        let mut through = default_run(Uniform { min: 0.0, max: 1.0 }, 7, false);
        let mut own = default_run(Gamma { alpha: 1.5, beta: 2.0 }, 7, false);
        let got: Vec<f64> = (0..20).map(|_| through.gamma(1.5, 2.0)).collect();
        assert_eq!(got, values(&mut own, 20));
        let mut through = default_run(Uniform { min: 0.0, max: 1.0 }, 8, false);
        let mut own = default_run(Erlang { k: 3, lambda: 0.5 }, 8, false);
        let got: Vec<f64> = (0..20).map(|_| through.erlang(3, 0.5)).collect();
        assert_eq!(got, values(&mut own, 20));
    }

    fn values(rv: &mut RandomVariable, n: usize) -> Vec<f64> {
        (0..n).map(|_| rv.value()).collect()
    }

    fn integers(rv: &mut RandomVariable, n: usize) -> Vec<u32> {
        (0..n).map(|_| rv.integer()).collect()
    }

    /// Relative tolerance 1e-12 (exact equality for expected zeros).
    fn assert_ns3(rv: &mut RandomVariable, expected: &[f64]) {
        let got = values(rv, expected.len());
        for (i, (g, e)) in got.iter().zip(expected).enumerate() {
            assert!(
                (g - e).abs() <= 1e-12 * e.abs(),
                "{:?} value {i}: got {g:.17}, ns-3 gives {e:.17}",
                rv.distribution()
            );
        }
    }

    // ---- Expected values from ns-3.37 (Debian libns3-dev 3.37-2, libns3-core.so.37) ----

    /// Output of a C++ program linked to ns-3.37's libns3-core, kept verbatim. It created
    /// each variable with CreateObject, called SetStream(s), set the attributes named in
    /// the label and printed the first ten GetValue() (GetInteger() for `_int` labels)
    /// with "%.17g". Unless a test says otherwise: seed 1 and run 1 (ns-3's defaults),
    /// explicit stream s from the label's `_sN` (generator stream 2^63 + s, substream 1).
    /// `emul_*` lines are for types ns-3.37 lacks, see the `later_ns3_*` tests.
    const NS3_3_37: &str = "\
auto_uniform_0 0.81653204416825098 0.60684585087558651 0.49557449204835446 0.38159269103111698 0.36907198577350314 0.80661085498869844 0.10088598937361637 0.58479547981113666 0.93904049445884841 0.62610460217803654
auto_uniform_1 0.83515007368084404 0.52616521866115873 0.41119243635982899 0.016284387881670307 0.44028261573491251 0.91782111486112516 0.63258490166106718 0.62268806377405239 0.27311092680484822 0.12011558375881087
after_sequential_uniform 0.66073436253535278
after_gamma_uniform 0.71153260837280718
uniform_2_7_s1 5.5130328791474081 5.4904175591671027 5.1054536930598253 6.4794458469200737 4.5508149819377621 2.7635985218986154 2.6783249278300407 3.0375897506761058 2.7265761427413295 2.6545674407738327
uniform_2_7_s1_anti 3.4869671208525919 3.5095824408328973 3.8945463069401747 2.5205541530799263 4.4491850180622379 6.236401478101385 6.3216750721699597 5.9624102493238942 6.2734238572586705 6.3454325592261673
uniform_int_0_10_s2 7 8 4 3 5 1 4 2 8 7
uniform_default_s0 0.95644401594539075 0.90941709679522476 0.54893489768227077 0.54805783787649831 0.8539024490424687 0.61442226865324945 0.46026768319673794 0.11855370473562987 0.26653172132526481 0.60070861967918299
constant_3.75 3.75 3.75 3.75 3.75 3.75 3.75 3.75 3.75 3.75 3.75
constant_3.75_int 3 3 3 3 3 3 3 3 3 3
sequential_1_10_2.5_3 1 1 1 3.5 3.5 3.5 6 6 6 8.5
sequential_default 0 1 2 3 4 5 6 7 8 9
exponential_2_0_s3 0.18890960056510961 1.3946819873688234 5.5360258180373849 1.0517818018912881 0.90629456818259946 1.8289066974270676 0.34867360114122337 2.8958360322287331 2.2871658129922419 0.028918313470702096
exponential_2_1.5_s3 0.18890960056510961 1.3946819873688234 1.0517818018912881 0.90629456818259946 0.34867360114122337 0.028918313470702096 0.0047248715465671477 0.56236269689943208 0.13598839446012487 0.48234428711478367
exponential_2_0_s3_anti 4.8129791053647324 1.3779417641528684 0.12968864221133841 1.7882200151813712 2.0191407506718813 1.0241048482002533 3.6653370955531304 0.53591358491462193 0.76743225387459135 8.4872964965166151
exponential_int_20_s3 1 13 55 10 9 18 3 28 22 0
normal_1_4_s4 -1.1401185379043643 0.32705831248316397 1.2157439159512256 1.8165933767747189 -3.8502125206193369 -1.1791986001219001 3.0418870269211258 3.4599574172715806 3.9445142373766244 1.4516212021511281
normal_1_4_s4_anti 3.1401185379043643 1.6729416875168364 0.78425608404877445 0.18340662322528112 5.8502125206193352 3.1791986001219033 -1.0418870269211258 -1.4599574172715806 -1.9445142373766244 0.54837879784887178
normal_1_4_b1_s4 0.32705831248316397 1.2157439159512256 1.8165933767747189 1.4516212021511281 1.2898821860621945 0.48602579233004839 0.16289886440789525 0.21798321078089811 1.6401196364193575 0.2580461581989153
lognormal_0.5_0.8_s5 3.1665482106121878 1.0706508654892759 1.4684743834399492 2.0723480810583972 1.1704491683050704 0.85552124251812323 3.6378929794961397 0.52565082327565005 0.49862443207705126 1.3520713997035647
lognormal_0.5_0.8_s5_anti 0.85843689963385106 2.5389059272994841 1.8510924392779542 1.3116917246212589 2.3224262121484474 3.1773399576357821 0.74721324782774001 5.1712690403865018 5.451561643571841 2.0104573094697638
gamma_2.5_1.5_s6 4.9657947109107354 2.1263808525037144 4.8213708492686598 5.1156863451225192 1.7583840146587084 1.3690723574427222 1.2192155046286401 2.7568289393198011 11.358472603572631 2.1489873986441173
gamma_0.5_2_s7 1.847794062621646 0.44780897437457373 0.81759894356469398 1.3656773685585637 1.0172487794955241 0.8864614142925088 3.3510329168990847 4.2255984804369406 4.8927834061240079 1.0178024648859894
gamma_2.5_1.5_s6_anti 1.9834133363900435 4.7127065904416723 2.0635702993345673 1.9040073794798025 5.4100981131343042 6.3532756483768882 6.796328245716956 3.798735698148473 0.36493587151985685 4.6745170682657013
erlang_3_2_s8 5.6312702447627352 3.0741535454435756 8.6687413031429497 3.5803726413786183 8.4745056773054994 2.6610378823921597 7.2523778918290542 5.1039709827345083 2.662526635994563 2.8892822561161009
triangular_3_1_6_s9 3.2890710974846384 2.1488073576578226 4.1886510121701859 3.4539500507515251 3.6367909278133554 2.6110599027288517 3.7140609395307855 2.8482541338193643 4.1070014695842794 4.0601806281334447
weibull_2_1.5_0_s10 3.2213200044584922 2.6774584901949483 0.20431814779172283 2.649176750502058 2.4716924224330823 2.2861875440958723 1.9650427988222583 5.1335294665050695 1.9655209910454905 1.5949174889226769
weibull_2_1.5_3_s10 2.6774584901949483 0.20431814779172283 2.649176750502058 2.4716924224330823 2.2861875440958723 1.9650427988222583 1.9655209910454905 1.5949174889226769 1.4600037628814297 0.86543532398780698
pareto_1.5_2.5_0_s11 1.8754425588678172 1.7892706587938862 1.6373133224011311 2.8351255758754528 1.5231893922042286 2.6865060761578201 2.4664416094542259 1.7527909978571397 2.3811076782344358 2.2974223768208661
pareto_1.5_2.5_2_s11 1.8754425588678172 1.7892706587938862 1.6373133224011311 1.5231893922042286 1.7527909978571397 1.6526453969249637 1.5982511561697099 1.8880622190212764 1.9587578257808453 1.5689153700598384
zipf_10_1.2_s12 1 1 2 2 1 1 6 9 7 2
zeta_2.5_s13 1 9 1 1 1 1 1 1 1 1
deterministic_3_1_4_1.5_5 3 1 4 1.5 5 3 1 4 1.5 5
empirical_sample_s15 1 2 4 2 4 8 9 4 2 4
empirical_interp_s15 1 1.9846472791721967 3.7356787978255177 1.9338125434936202 2.062947738549314 5.9547225565142696 8.4629610582012482 2.4037782881996947 1.3462821461012011 3.9144333286371089
empirical_interp_s15_anti 7.497426535437052 3.36403877498894 1.7988272677539079 3.4657082463460931 3.270385594784019 1.2594328007261939 1 2.9295550451336383 5.5378456987142357 1.7094500023481123
empirical_sample_s15_int 1 2 4 2 4 8 9 4 2 4
emul_bernoulli_0.3_s16 0 1 1 0 1 0 0 0 0 0
emul_binomial_10_0.3_s17 3 4 3 2 3 1 0 1 5 3
emul_laplace_1_2_0_s18 1.4463829103138823 2.5467382402065004 1.6845100657540162 -2.9308668702505214 3.6900284331620661 1.0233948612465447 -0.37483650221699549 0.9836753841483572 3.9616521142911796 -1.2468488630361207
seed3_run7_uniform_s0 0.27084280558286788 0.51003373183473399 0.28654471565999579 0.11952329773009894 0.010860335374937804 0.79963664974188975 0.16146974209363257 0.68486958077477134 0.74174918403938195 0.1449095625759077
seed3_run7_normal_s2 0.69693763052308544 1.4897023920901771 0.070835961441328019 -0.20957336312001548 1.0935011426836447 -1.5523590075372757 0.3612497148572506 -0.66588573482172841 1.1264860823801948 0.74797578454527835
auto_index 45
seed3_run7_exponential_auto 1.0030989690461627 0.20223774048134172 0.27371485831648701 0.48123372560291955 0.10102610841226466 0.19229947550984325 0.58538936363801908 0.10300149106902109 0.074384334762583104 0.14803214757462077
";

    /// The numbers of the line labelled `label`.
    fn ns3(label: &str) -> Vec<f64> {
        let line = NS3_3_37
            .lines()
            .find(|line| line.split(' ').next() == Some(label))
            .unwrap_or_else(|| panic!("no ns-3 line {label}"));
        line.split(' ').skip(1).map(|v| v.parse().unwrap()).collect()
    }

    /// Compares the first values of a seed-1, run-1 variable on explicit stream `stream`.
    fn check(label: &str, dist: Distribution, stream: i64, anti: bool) {
        assert_ns3(&mut default_run(dist, stream, anti), &ns3(label));
    }

    fn check_integers(label: &str, dist: Distribution, stream: i64) {
        let expected: Vec<u32> = ns3(label).iter().map(|&v| v as u32).collect();
        let mut rv = default_run(dist, stream, false);
        assert_eq!(integers(&mut rv, expected.len()), expected, "{label}");
    }

    fn ns3_default(name: &str) -> Distribution {
        defaults_for(name).unwrap()
    }

    #[test]
    fn ns3_uniform() {
        let dist = Uniform { min: 2.0, max: 7.0 };
        check("uniform_2_7_s1", dist.clone(), 1, false);
        check("uniform_2_7_s1_anti", dist, 1, true);
        check("uniform_default_s0", ns3_default("ns3::UniformRandomVariable"), 0, false);
        // GetInteger draws from Uniform(Min, Max + 1): 0..=10 here.
        check_integers("uniform_int_0_10_s2", Uniform { min: 0.0, max: 10.0 }, 2);
    }

    #[test]
    fn ns3_automatic_streams() {
        // Stream attribute left at -1: the first two UniformRandomVariable objects
        // created get automatic streams 0 and 1 (substream = run = 1).
        let auto = |index| {
            let dist = ns3_default("ns3::UniformRandomVariable");
            RandomVariable::new(dist, RngStream::new(1, index, 1), false)
        };
        assert_ns3(&mut auto(0), &ns3("auto_uniform_0"));
        assert_ns3(&mut auto(1), &ns3("auto_uniform_1"));
        // A SequentialRandomVariable then takes streams 2 and 3 (its Increment is a
        // ConstantRandomVariable object), so the next uniform gets stream 4; a
        // GammaRandomVariable takes one stream (5), the next uniform gets 6.
        assert_ns3(&mut auto(4), &ns3("after_sequential_uniform"));
        assert_ns3(&mut auto(6), &ns3("after_gamma_uniform"));
    }

    #[test]
    fn ns3_constant() {
        let dist = Constant { constant: 3.75 };
        check("constant_3.75", dist.clone(), 3, false);
        check_integers("constant_3.75_int", dist, 3);
    }

    #[test]
    fn ns3_sequential() {
        let dist = Sequential { min: 1.0, max: 10.0, increment: 2.5, consecutive: 3 };
        check("sequential_1_10_2.5_3", dist, 3, false);
        // Min = Max = 0: the wrap adds the overshoot back, so the defaults count 0, 1, 2...
        check("sequential_default", ns3_default("ns3::SequentialRandomVariable"), 3, false);
    }

    #[test]
    fn ns3_exponential() {
        let dist = Exponential { mean: 2.0, bound: 0.0 };
        check("exponential_2_0_s3", dist.clone(), 3, false);
        check("exponential_2_0_s3_anti", dist, 3, true);
        // Values above the bound are redrawn: 5.53, 1.82, 2.89, 2.28 disappear.
        check("exponential_2_1.5_s3", Exponential { mean: 2.0, bound: 1.5 }, 3, false);
        check_integers("exponential_int_20_s3", Exponential { mean: 20.0, bound: 0.0 }, 3);
    }

    #[test]
    fn ns3_normal() {
        let dist = Normal { mean: 1.0, variance: 4.0, bound: NORMAL_INFINITE_BOUND };
        check("normal_1_4_s4", dist.clone(), 4, false);
        check("normal_1_4_s4_anti", dist, 4, true);
        // |x - 1| <= 1: an out-of-bound first value falls back to the pair's second
        // one, an out-of-bound pair is redrawn.
        let bounded = Normal { mean: 1.0, variance: 4.0, bound: 1.0 };
        check("normal_1_4_b1_s4", bounded, 4, false);
    }

    #[test]
    fn ns3_log_normal() {
        let dist = LogNormal { mu: 0.5, sigma: 0.8 };
        check("lognormal_0.5_0.8_s5", dist.clone(), 5, false);
        check("lognormal_0.5_0.8_s5_anti", dist, 5, true);
    }

    #[test]
    fn ns3_gamma() {
        let dist = Gamma { alpha: 2.5, beta: 1.5 };
        check("gamma_2.5_1.5_s6", dist.clone(), 6, false);
        check("gamma_2.5_1.5_s6_anti", dist, 6, true);
        let small_alpha = Gamma { alpha: 0.5, beta: 2.0 };
        check("gamma_0.5_2_s7", small_alpha, 7, false);
    }

    #[test]
    fn ns3_erlang() {
        check("erlang_3_2_s8", Erlang { k: 3, lambda: 2.0 }, 8, false);
    }

    #[test]
    fn ns3_triangular() {
        let dist = Triangular { mean: 3.0, min: 1.0, max: 6.0 };
        check("triangular_3_1_6_s9", dist, 9, false);
    }

    #[test]
    fn ns3_weibull() {
        let weibull = |bound| Weibull { scale: 2.0, shape: 1.5, bound };
        check("weibull_2_1.5_0_s10", weibull(0.0), 10, false);
        check("weibull_2_1.5_3_s10", weibull(3.0), 10, false);
    }

    #[test]
    fn ns3_pareto() {
        let pareto = |bound| Pareto { scale: 1.5, shape: 2.5, bound };
        check("pareto_1.5_2.5_0_s11", pareto(0.0), 11, false);
        check("pareto_1.5_2.5_2_s11", pareto(2.0), 11, false);
    }

    #[test]
    fn ns3_zipf() {
        check("zipf_10_1.2_s12", Zipf { n: 10, alpha: 1.2 }, 12, false);
    }

    #[test]
    fn ns3_zeta() {
        check("zeta_2.5_s13", Zeta { alpha: 2.5 }, 13, false);
    }

    #[test]
    fn ns3_deterministic() {
        let values = vec![3.0, 1.0, 4.0, 1.5, 5.0];
        check("deterministic_3_1_4_1.5_5", Deterministic { values }, 14, false);
    }

    /// ns-3: CDF(1, 0.1), CDF(2, 0.4), CDF(4, 0.7), CDF(8, 0.95), CDF(9, 1.0).
    fn empirical(interpolate: bool) -> Distribution {
        Empirical { points: vec![(1.0, 0.1), (2.0, 0.4), (4.0, 0.7), (8.0, 0.95), (9.0, 1.0)], interpolate }
    }

    #[test]
    fn ns3_empirical() {
        check("empirical_sample_s15", empirical(false), 15, false);
        check_integers("empirical_sample_s15_int", empirical(false), 15);
        check("empirical_interp_s15", empirical(true), 15, false);
        check("empirical_interp_s15_anti", empirical(true), 15, true);
    }

    #[test]
    fn ns3_other_seed_and_run() {
        let uniform = ns3_default("ns3::UniformRandomVariable");
        let normal = ns3_default("ns3::NormalRandomVariable");
        assert_ns3(&mut explicit(uniform, 3, 7, 0, false), &ns3("seed3_run7_uniform_s0"));
        assert_ns3(&mut explicit(normal, 3, 7, 2, false), &ns3("seed3_run7_normal_s2"));
        // An automatic-stream ExponentialRandomVariable; its index (every object the
        // program created before took one) is printed as `auto_index`.
        let index = ns3("auto_index")[0] as u64;
        let exponential = ns3_default("ns3::ExponentialRandomVariable");
        let mut rv = RandomVariable::new(exponential, RngStream::new(3, index, 7), false);
        assert_ns3(&mut rv, &ns3("seed3_run7_exponential_auto"));
    }

    // ---- Types ns-3.37 does not have ----
    // Bernoulli, Binomial and Laplacian appeared in later ns-3 releases. The `emul_*`
    // lines apply their published formulas (v <= p; count of v <= p over the trials;
    // location - scale*sgn(v)*ln(1-2|v|) with v = u - 0.5) to the uniforms of ns-3.37's
    // own RngStream(1, 2^63 + s, 1), printed by the same C++ program.

    #[test]
    fn later_ns3_bernoulli() {
        check("emul_bernoulli_0.3_s16", Bernoulli { probability: 0.3 }, 16, false);
    }

    #[test]
    fn later_ns3_binomial() {
        let dist = Binomial { trials: 10, probability: 0.3 };
        check("emul_binomial_10_0.3_s17", dist, 17, false);
    }

    #[test]
    fn later_ns3_laplace() {
        let dist = Laplace { location: 1.0, scale: 2.0, bound: 0.0 };
        check("emul_laplace_1_2_0_s18", dist, 18, false);
    }

    #[test]
    fn laplace_antithetic_mirrors_location() {
        let dist = Laplace { location: 1.0, scale: 2.0, bound: 0.0 };
        let plain = values(&mut default_run(dist.clone(), 18, false), 20);
        let anti = values(&mut default_run(dist, 18, true), 20);
        for (p, a) in plain.iter().zip(&anti) {
            assert!(a.is_finite());
            // 1 - u is centred to -(u - 0.5) up to rounding, so x' - loc = -(x - loc).
            assert!(((a - 1.0) + (p - 1.0)).abs() < 1e-9, "{p} vs {a}");
        }
    }

    #[test]
    fn beta_is_ratio_of_gammas_on_one_stream() {
        let mut beta = default_run(Beta { alpha: 2.0, beta: 3.0 }, 19, false);
        let mut gammas = Sampler {
            rng: RngStream::new(1, explicit_stream_index(19), 1),
            antithetic: false,
            state: State::default(),
        };
        for _ in 0..20 {
            let x = gammas.gamma(2.0, 1.0);
            let y = gammas.gamma(3.0, 1.0);
            assert_eq!(beta.value(), x / (x + y));
        }
    }

    #[test]
    fn zipf_scan_matches_table() {
        let table = ZipfTable::new(50, 0.8);
        let mut rng = RngStream::new(1, 0, 1);
        for _ in 0..2000 {
            let u = rng.rand_u01();
            assert_eq!(table.sample(50, 0.8, u), zipf_scan(table.c, 50, 0.8, u));
        }
        assert_eq!(table.sample(50, 0.8, 1.0), zipf_scan(table.c, 50, 0.8, 1.0));
    }

    #[test]
    fn large_zipf_uses_scan() {
        let n = ZIPF_TABLE_MAX + 1;
        let mut rv = default_run(Zipf { n, alpha: 1.1 }, 12, false);
        let v = rv.value();
        assert!(v >= 1.0 && v <= f64::from(n));
        assert!(rv.sampler.state.zipf.as_ref().unwrap().cumulative.is_empty());
    }

    #[test]
    fn integer_truncates_and_saturates() {
        let mut neg = default_run(Constant { constant: -2.5 }, 0, false);
        assert_eq!(neg.integer(), 0);
        let mut big = default_run(Constant { constant: 1e12 }, 0, false);
        assert_eq!(big.integer(), u32::MAX);
        let mut frac = default_run(Constant { constant: 7.9 }, 0, false);
        assert_eq!(frac.integer(), 7);
    }

    #[test]
    #[allow(clippy::approx_constant)] // ns-3's Zeta default is the literal 3.14
    fn defaults_match_ns3_attribute_defaults() {
        // ns-3.37's TypeId initial values, printed by the C++ program.
        let cases = [
            ("ns3::UniformRandomVariable", Uniform { min: 0.0, max: 1.0 }),
            ("ns3::ConstantRandomVariable", Constant { constant: 0.0 }),
            (
                "ns3::SequentialRandomVariable",
                Sequential { min: 0.0, max: 0.0, increment: 1.0, consecutive: 1 },
            ),
            ("ns3::ExponentialRandomVariable", Exponential { mean: 1.0, bound: 0.0 }),
            ("ns3::ParetoRandomVariable", Pareto { scale: 1.0, shape: 2.0, bound: 0.0 }),
            ("ns3::WeibullRandomVariable", Weibull { scale: 1.0, shape: 1.0, bound: 0.0 }),
            ("ns3::NormalRandomVariable", Normal { mean: 0.0, variance: 1.0, bound: 1e307 }),
            ("ns3::LogNormalRandomVariable", LogNormal { mu: 0.0, sigma: 1.0 }),
            ("ns3::GammaRandomVariable", Gamma { alpha: 1.0, beta: 1.0 }),
            ("ns3::ErlangRandomVariable", Erlang { k: 1, lambda: 1.0 }),
            ("ns3::TriangularRandomVariable", Triangular { mean: 0.5, min: 0.0, max: 1.0 }),
            ("ns3::ZipfRandomVariable", Zipf { n: 1, alpha: 0.0 }),
            ("ns3::ZetaRandomVariable", Zeta { alpha: 3.14 }),
            ("ns3::DeterministicRandomVariable", Deterministic { values: vec![] }),
            ("ns3::EmpiricalRandomVariable", Empirical { points: vec![], interpolate: false }),
        ];
        for (name, dist) in cases {
            assert_eq!(defaults_for(name), Some(dist.clone()), "{name}");
            assert_eq!(dist.ns3_type_name(), name);
        }
        assert_eq!(defaults_for("UniformRandomVariable"), None);
        assert_eq!(defaults_for("ns3::NoSuchRandomVariable"), None);
    }

    #[test]
    fn every_default_round_trips_and_validates_when_it_can() {
        let names = [
            "Uniform",
            "Constant",
            "Sequential",
            "Exponential",
            "Normal",
            "LogNormal",
            "Gamma",
            "Erlang",
            "Triangular",
            "Weibull",
            "Pareto",
            "Zipf",
            "Zeta",
            "Bernoulli",
            "Binomial",
            "Laplacian",
            "Beta",
        ];
        for short in names {
            let name = format!("ns3::{short}RandomVariable");
            let dist = defaults_for(&name).unwrap();
            assert_eq!(dist.ns3_type_name(), name);
            assert_eq!(dist.validate(), Ok(()), "{name}");
        }
        // No values by default, as in ns-3: these need values before use.
        assert!(defaults_for("ns3::DeterministicRandomVariable").unwrap().validate().is_err());
        assert!(defaults_for("ns3::EmpiricalRandomVariable").unwrap().validate().is_err());
    }

    #[test]
    fn validate_reports_the_bad_parameter() {
        let cases: Vec<(Distribution, &str)> = vec![
            (Uniform { min: 5.0, max: 3.0 }, "Min (5) must not be greater than Max (3)"),
            (Uniform { min: f64::NAN, max: 3.0 }, "Min"),
            (Constant { constant: f64::INFINITY }, "Constant"),
            (Sequential { min: 0.0, max: 1.0, increment: 1.0, consecutive: 0 }, "Consecutive"),
            (Exponential { mean: 0.0, bound: 0.0 }, "Mean"),
            (Exponential { mean: 1.0, bound: -1.0 }, "Bound"),
            (Normal { mean: 0.0, variance: -1.0, bound: 1.0 }, "Variance"),
            (Normal { mean: 0.0, variance: 1.0, bound: 0.0 }, "Bound"),
            (LogNormal { mu: 0.0, sigma: -0.1 }, "Sigma"),
            (Gamma { alpha: 0.0, beta: 1.0 }, "Alpha"),
            (Gamma { alpha: 1.0, beta: -1.0 }, "Beta"),
            (Erlang { k: 0, lambda: 1.0 }, "K must be at least 1"),
            (Erlang { k: 1, lambda: 0.0 }, "Lambda"),
            (Triangular { mean: 0.1, min: 0.0, max: 1.0 }, "mode"),
            (Triangular { mean: 1.0, min: 1.0, max: 1.0 }, "less than Max"),
            (Weibull { scale: 1.0, shape: 0.0, bound: 0.0 }, "Shape"),
            (Pareto { scale: 2.0, shape: 1.0, bound: 1.0 }, "at least Scale"),
            (Zipf { n: 0, alpha: 1.0 }, "N must be at least 1"),
            (Zeta { alpha: 1.0 }, "greater than 1"),
            (Deterministic { values: vec![] }, "empty"),
            (Empirical { points: vec![], interpolate: false }, "no points"),
            (
                Empirical { points: vec![(1.0, 0.5), (2.0, 0.4), (3.0, 1.0)], interpolate: false },
                "cdf must be non-decreasing",
            ),
            (
                Empirical { points: vec![(2.0, 0.5), (1.0, 1.0)], interpolate: false },
                "values must be non-decreasing",
            ),
            (
                Empirical { points: vec![(1.0, 0.5), (2.0, 0.9)], interpolate: true },
                "last cdf (0.9) must be 1",
            ),
            (Empirical { points: vec![(1.0, -0.1), (2.0, 1.0)], interpolate: true }, "point 0 cdf"),
            (Bernoulli { probability: 1.5 }, "Probability"),
            (Binomial { trials: 3, probability: f64::NAN }, "Probability"),
            (Laplace { location: 0.0, scale: 0.0, bound: 0.0 }, "Scale"),
            (Beta { alpha: 1.0, beta: 0.0 }, "Beta"),
        ];
        for (dist, needle) in cases {
            let message = dist.validate().expect_err(&format!("{dist:?} should fail"));
            assert!(message.starts_with(dist.ns3_type_name()), "{message}");
            assert!(message.contains(needle), "{message:?} lacks {needle:?}");
        }
    }

    #[test]
    fn clone_continues_identically() {
        let mut a = default_run(defaults_for("ns3::NormalRandomVariable").unwrap(), 4, false);
        a.value(); // leaves a cached second value behind
        let mut b = a.clone();
        assert_eq!(values(&mut a, 7), values(&mut b, 7));
        assert_eq!(a.stream(), b.stream());
        assert!(!a.is_antithetic());
    }

    /// Distributions whose values must lie in `[low, high]`.
    fn bounded_distribution() -> impl Strategy<Value = (Distribution, f64, f64)> {
        let pair = (-1e3f64..1e3, 0.0f64..1e3);
        prop_oneof![
            pair.prop_map(|(min, width)| (Uniform { min, max: min + width }, min, min + width)),
            (-1e3f64..1e3, 0.1f64..1e3, 0.0f64..=1.0).prop_map(|(min, width, t)| {
                let max = min + width;
                // A mode at fraction t of the range, expressed through the mean.
                let mode = (min + t * width).clamp(min, max);
                let mean = (min + max + mode) / 3.0;
                (Triangular { mean, min, max }, min, max)
            }),
            // Bounds are scaled so that a fair share of draws is accepted: a valid but
            // tiny bound (e.g. Weibull shape 5, bound 1e-3 * scale) would redraw for ages.
            (0.1f64..10.0, 0.05f64..10.0).prop_map(|(mean, k)| (
                Exponential { mean, bound: mean * k },
                0.0,
                mean * k
            )),
            (0.1f64..10.0, 0.1f64..5.0, 0.5f64..10.0).prop_map(|(scale, shape, k)| (
                Weibull { scale, shape, bound: scale * k },
                0.0,
                scale * k
            )),
            (0.1f64..10.0, 0.1f64..5.0, 1.1f64..10.0).prop_map(|(scale, shape, k)| (
                Pareto { scale, shape, bound: scale * k },
                scale,
                scale * k
            )),
            (-10.0f64..10.0, 0.01f64..10.0, 0.1f64..3.0).prop_map(|(mean, variance, k)| (
                Normal { mean, variance, bound: variance.sqrt() * k },
                mean - variance.sqrt() * k,
                mean + variance.sqrt() * k
            )),
            (-10.0f64..10.0, 0.1f64..5.0, 0.1f64..5.0).prop_map(|(location, scale, k)| (
                Laplace { location, scale, bound: scale * k },
                location - scale * k,
                location + scale * k
            )),
            (1u32..200, 0.0f64..3.0).prop_map(|(n, alpha)| (Zipf { n, alpha }, 1.0, f64::from(n))),
            (0.1f64..5.0, 0.1f64..5.0).prop_map(|(alpha, beta)| (Beta { alpha, beta }, 0.0, 1.0)),
            (0u32..50, 0.0f64..=1.0).prop_map(|(trials, probability)| (
                Binomial { trials, probability },
                0.0,
                f64::from(trials)
            )),
        ]
    }

    proptest! {
        #[test]
        fn bounded_values_stay_in_range(
            (dist, low, high) in bounded_distribution(),
            stream in 0i64..1000,
            anti: bool,
        ) {
            prop_assert_eq!(dist.validate(), Ok(()));
            let mut rv = default_run(dist, stream, anti);
            for _ in 0..50 {
                let v = rv.value();
                // Rounding in `min + u * (max - min)` may land a hair outside.
                let slack = 1e-9 * (1.0 + low.abs().max(high.abs()));
                prop_assert!(v >= low - slack && v <= high + slack, "{} not in [{}, {}]", v, low, high);
            }
        }

        #[test]
        fn empirical_values_are_within_points(
            mut cdfs in proptest::collection::vec(0.0f64..1.0, 1..8),
            interpolate: bool,
            anti: bool,
        ) {
            cdfs.sort_by(f64::total_cmp);
            let mut points: Vec<(f64, f64)> =
                cdfs.iter().enumerate().map(|(i, &c)| (i as f64, c)).collect();
            points.push((points.len() as f64, 1.0));
            let dist = Empirical { points: points.clone(), interpolate };
            prop_assert_eq!(dist.validate(), Ok(()));
            let top = points.len() as f64 - 1.0;
            let mut rv = default_run(dist, 15, anti);
            for _ in 0..50 {
                let v = rv.value();
                prop_assert!((0.0..=top).contains(&v), "{}", v);
                if !interpolate {
                    prop_assert_eq!(v.fract(), 0.0);
                }
            }
        }

        #[test]
        fn same_stream_gives_same_values(seed in 1u32..1000, run in 0u64..100, stream in 0i64..100) {
            let dist = Gamma { alpha: 1.7, beta: 0.5 };
            let mut a = explicit(dist.clone(), seed, run, stream, false);
            let mut b = explicit(dist, seed, run, stream, false);
            prop_assert_eq!(values(&mut a, 20), values(&mut b, 20));
        }

        #[test]
        fn uniform_integer_is_within_min_max(min in 0u32..1000, width in 0u32..1000, stream in 0i64..100) {
            let max = min + width;
            let dist = Uniform { min: f64::from(min), max: f64::from(max) };
            let mut rv = default_run(dist, stream, false);
            for v in integers(&mut rv, 50) {
                prop_assert!(v >= min && v <= max);
            }
        }
    }
}
