//! Special functions the error models share.

use std::f64::consts::FRAC_1_SQRT_2;

/// The complementary error function, erfc(x) = 1 − erf(x).
///
/// fdlibm's rational approximations (through the `libm` crate), the algorithm of the C
/// library's `erfc` that ns-3 calls: under 1 ulp, and a few times faster than a series.
pub fn erfc(x: f64) -> f64 {
    libm::erfc(x)
}

/// The Gaussian tail Q(x) = ½·erfc(x/√2).
pub fn q_function(x: f64) -> f64 {
    0.5 * erfc(x * FRAC_1_SQRT_2)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against values to 16 digits (Abramowitz & Stegun table 7.1, extended).
    #[test]
    fn erfc_known_values() {
        let cases = [
            (0.0, 1.0),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_13),
            (-1.0, 1.842_700_792_949_715),
            (3.0, 2.209_049_699_858_544e-5),
            (6.0, 2.151_973_671_249_891_3e-17),
        ];
        for (x, want) in cases {
            let got = erfc(x);
            assert!((got - want).abs() <= 4.0 * f64::EPSILON * want, "erfc({x}) = {got}, not {want}");
        }
        assert!(erfc(f64::NAN).is_nan());
        assert_eq!(erfc(30.0), 0.0);
        assert!((q_function(1.0) - 0.158_655_253_931_457_05).abs() < 1e-16);
    }
}
