//! sin/cos, exp and ln as short polynomials, for the quadrature nodes of the contact integrals
//! (MODEL §4.5–4.8), which need some forty of them per tire and step. Each is a truncated
//! Taylor series (after a range reduction for exp and ln), good to a unit or two in the last
//! place (the cosine near ±π/2: in absolute terms; the tests bound the error against the
//! standard library), and free of branches and
//! table look-ups: the `_each` forms run over a whole block of nodes and compile to vector
//! instructions. Arguments outside the range a polynomial is written for go to the standard
//! library, so every input gives the standard library's answer to round-off.

use std::f64::consts::{LN_2, LOG2_E, SQRT_2};

/// The polynomial sin and cos cover |x| ≤ this (the contact angles lie within ±90°).
const SIN_COS_RANGE: f64 = 1.6;
/// The polynomial exp covers |x| < this (2ᵏ of the reduction is then a normal number).
const EXP_RANGE: f64 = 700.0;

/// ln 2 in two parts: `LN2_HI` has 41 significant bits (k·LN2_HI is exact for |k| < 2¹²),
/// `LN2_LO` the rest of ln 2 (2.319…e-17 being the error of the f64 `LN_2`).
const LN2_HI: f64 = f64::from_bits(LN_2.to_bits() & !((1u64 << 12) - 1));
const LN2_LO: f64 = (LN_2 - LN2_HI) + 2.319_046_813_846_299_6e-17;

/// 1.5·2⁵²: adding it to an f64 of magnitude below 2⁵¹ rounds it to an integer, which then
/// sits in the low bits of the sum.
const ROUND: f64 = 6_755_399_441_055_744.0;
/// 2⁵²: the f64 whose low mantissa bits are an integer below 2⁵².
const TWO_52: f64 = 4_503_599_627_370_496.0;

/// c₀ + c₁·y + … + c_{N−1}·y^{N−1} by Estrin's scheme: pairs of terms first, then pairs of pairs
/// (in y², y⁴, y⁸), so that the chain of dependent operations is about log₂ N long instead of N
/// (up to 16 coefficients).
#[inline(always)]
fn estrin<const N: usize>(y: f64, c: [f64; N]) -> f64 {
    debug_assert!((2..=16).contains(&N));
    let at = |i: usize| if i < N { c[i] } else { 0.0 };
    let y2 = y * y;
    let y4 = y2 * y2;
    let y8 = y4 * y4;
    let pair = |i: usize| at(i) + at(i + 1) * y;
    let quad = |i: usize| pair(i) + pair(i + 2) * y2;
    let oct = |i: usize| quad(i) + quad(i + 4) * y4;
    if N <= 8 { oct(0) } else { oct(0) + oct(8) * y8 }
}

/// sin x for |x| ≤ 1.6: Taylor to x²¹ (the next term is below 2e-18).
#[inline(always)]
fn sin_poly(x: f64) -> f64 {
    let x2 = x * x;
    // sin x = x + x³·(−1/6 + x²/120 − …)
    let p = estrin(
        x2,
        [
            -1.0 / 6.0,
            1.0 / 120.0,
            -1.0 / 5040.0,
            1.0 / 362_880.0,
            -1.0 / 39_916_800.0,
            1.0 / 6_227_020_800.0,
            -1.0 / 1_307_674_368_000.0,
            1.0 / 355_687_428_096_000.0,
            -1.0 / 121_645_100_408_832_000.0,
            1.0 / 51_090_942_171_709_440_000.0,
        ],
    );
    x + x * x2 * p
}

/// cos x for |x| ≤ 1.6: Taylor to x²² (the next term is below 2e-19).
#[inline(always)]
fn cos_poly(x: f64) -> f64 {
    let x2 = x * x;
    // cos x = 1 + x²·(−1/2 + x²/24 − …)
    let p = estrin(
        x2,
        [
            -0.5,
            1.0 / 24.0,
            -1.0 / 720.0,
            1.0 / 40_320.0,
            -1.0 / 3_628_800.0,
            1.0 / 479_001_600.0,
            -1.0 / 87_178_291_200.0,
            1.0 / 20_922_789_888_000.0,
            -1.0 / 6_402_373_705_728_000.0,
            1.0 / 2_432_902_008_176_640_000.0,
            -1.0 / 1_124_000_727_777_607_680_000.0,
        ],
    );
    1.0 + x2 * p
}

/// eˣ for |x| < 700.
#[inline(always)]
fn exp_poly(x: f64) -> f64 {
    // x = k·ln 2 + r with |r| ≤ ln 2 / 2, eˣ = 2ᵏ·eʳ.
    let t = x * LOG2_E + ROUND;
    let k = t - ROUND;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // Taylor to r¹³ (the next term is below 5e-18).
    let p = estrin(
        r,
        [
            1.0,
            1.0,
            0.5,
            1.0 / 6.0,
            1.0 / 24.0,
            1.0 / 120.0,
            1.0 / 720.0,
            1.0 / 5040.0,
            1.0 / 40_320.0,
            1.0 / 362_880.0,
            1.0 / 3_628_800.0,
            1.0 / 39_916_800.0,
            1.0 / 479_001_600.0,
            1.0 / 6_227_020_800.0,
        ],
    );
    // 2ᵏ: k + 1023 (in [13, 2033]) is the low 12 bits of t's bits plus 1023, shifted into the
    // exponent field.
    p * f64::from_bits(t.to_bits().wrapping_add(1023) << 52)
}

/// ln x for a positive normal x.
#[inline(always)]
fn ln_poly(x: f64) -> f64 {
    // x = 2ᵉ·m with m ∈ [1, 2), then m halved (and e raised) above √2.
    let bits = x.to_bits();
    let biased = f64::from_bits((bits >> 52) | TWO_52.to_bits()) - TWO_52;
    let m = f64::from_bits((bits & ((1u64 << 52) - 1)) | 1.0f64.to_bits());
    let high = m > SQRT_2;
    let m = if high { 0.5 * m } else { m };
    let e = biased - 1023.0 + if high { 1.0 } else { 0.0 };
    // ln m = 2·atanh s with s = (m − 1)/(m + 1), |s| ≤ 0.1716: the odd series to s²¹ (the next
    // term is below 1e-18 of the sum).
    let f = m - 1.0;
    let s = f / (2.0 + f);
    let s2 = s * s;
    let p = estrin(
        s2,
        [
            1.0 / 3.0,
            1.0 / 5.0,
            1.0 / 7.0,
            1.0 / 9.0,
            1.0 / 11.0,
            1.0 / 13.0,
            1.0 / 15.0,
            1.0 / 17.0,
            1.0 / 19.0,
            1.0 / 21.0,
        ],
    );
    let ln_m = 2.0 * s + 2.0 * s * s2 * p;
    e * LN2_HI + (ln_m + e * LN2_LO)
}

/// sin x and cos x.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= SIN_COS_RANGE {
        (sin_poly(x), cos_poly(x))
    } else {
        x.sin_cos()
    }
}

/// eˣ.
#[inline]
pub fn exp(x: f64) -> f64 {
    if x.abs() < EXP_RANGE {
        exp_poly(x)
    } else {
        x.exp()
    }
}

/// ln x.
#[inline]
pub fn ln(x: f64) -> f64 {
    if (f64::MIN_POSITIVE..f64::INFINITY).contains(&x) {
        ln_poly(x)
    } else {
        x.ln()
    }
}

/// sin and cos of every element of `x`.
#[inline]
pub fn sin_cos_each<const N: usize>(x: &[f64; N], sin: &mut [f64; N], cos: &mut [f64; N]) {
    if x.iter().all(|v| v.abs() <= SIN_COS_RANGE) {
        for i in 0..N {
            sin[i] = sin_poly(x[i]);
            cos[i] = cos_poly(x[i]);
        }
    } else {
        for i in 0..N {
            (sin[i], cos[i]) = x[i].sin_cos();
        }
    }
}

/// eˣ of every element, in place.
#[inline]
pub fn exp_each<const N: usize>(x: &mut [f64; N]) {
    if x.iter().all(|v| v.abs() < EXP_RANGE) {
        for v in x.iter_mut() {
            *v = exp_poly(*v);
        }
    } else {
        for v in x.iter_mut() {
            *v = v.exp();
        }
    }
}

/// ln x of every element, in place.
#[inline]
pub fn ln_each<const N: usize>(x: &mut [f64; N]) {
    if x.iter()
        .all(|v| (f64::MIN_POSITIVE..f64::INFINITY).contains(v))
    {
        for v in x.iter_mut() {
            *v = ln_poly(*v);
        }
    } else {
        for v in x.iter_mut() {
            *v = v.ln();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// |a − b| in units of the last place of b.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let ulp = f64::from_bits(b.abs().to_bits() + 1) - b.abs();
        (a - b).abs() / ulp
    }

    /// A deterministic spread of test points over [lo, hi].
    fn points(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
        (0..=n).map(move |i| {
            // A little irregular, so the points do not all fall on round numbers.
            let u = (i as f64 + 0.5 * ((i * 7919) % 1000) as f64 / 1000.0) / (n as f64 + 0.5);
            lo + (hi - lo) * u
        })
    }

    #[test]
    fn sin_cos_is_within_a_few_units_of_round_off_of_the_standard_library() {
        // Absolute error in units of f64::EPSILON (the functions are at most 1), and relative
        // error where they are not small (near ±π/2 the cosine is a difference of nearly
        // equal terms, exact in absolute terms only, which is all the integrands need).
        let (mut absolute, mut relative): (f64, f64) = (0.0, 0.0);
        for x in points(-1.6, 1.6, 200_000) {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            absolute = absolute.max((s - s0).abs().max((c - c0).abs()) / f64::EPSILON);
            for (a, b) in [(s, s0), (c, c0)] {
                if b.abs() > 0.5 {
                    relative = relative.max(ulps(a, b));
                }
            }
        }
        assert!(absolute <= 2.0 && relative <= 4.0, "{absolute} {relative}");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(100.0), 100f64.sin_cos());
        assert!(sin_cos(f64::NAN).0.is_nan());
        let x = [0.3, -0.01, 1.2, 1.55];
        let (mut s, mut c) = ([0.0; 4], [0.0; 4]);
        sin_cos_each(&x, &mut s, &mut c);
        for i in 0..4 {
            assert_eq!((s[i], c[i]), sin_cos(x[i]));
        }
        sin_cos_each(&[0.3, 2.0], &mut [0.0; 2], &mut [0.0; 2]);
    }

    #[test]
    fn exp_is_within_two_ulps_of_the_standard_library() {
        let mut worst: f64 = 0.0;
        for x in points(-699.0, 699.0, 200_000).chain(points(-2.0, 2.0, 100_000)) {
            worst = worst.max(ulps(exp(x), x.exp()));
        }
        assert!(worst <= 2.0, "{worst}");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-800.0), 0.0);
        assert_eq!(exp(800.0), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
        let mut x = [0.5, -30.0, 12.0];
        exp_each(&mut x);
        assert_eq!(x, [exp(0.5), exp(-30.0), exp(12.0)]);
        let mut x = [0.5, -800.0];
        exp_each(&mut x);
        assert_eq!(x, [0.5f64.exp(), 0.0]);
    }

    #[test]
    fn ln_is_within_two_ulps_of_the_standard_library() {
        let mut worst: f64 = 0.0;
        for x in points(1e-6, 4.0, 200_000).chain(points(0.5, 1.5, 100_000)) {
            let (a, b) = (ln(x), x.ln());
            // Near x = 1 the logarithm is small: compare against ln's slope there.
            let err = if b.abs() < 0.25 {
                (a - b).abs() / f64::EPSILON
            } else {
                ulps(a, b)
            };
            worst = worst.max(err);
        }
        for e in -1000..1000 {
            let x = 1.37 * 2f64.powi(e);
            worst = worst.max(ulps(ln(x), x.ln()));
        }
        assert!(worst <= 2.0, "{worst}");
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(ln(0.0), f64::NEG_INFINITY);
        assert!(ln(-1.0).is_nan());
        let mut x = [0.5, 3.0, 1e-3];
        ln_each(&mut x);
        assert_eq!(x, [ln(0.5), ln(3.0), ln(1e-3)]);
        let mut x = [0.5, 0.0];
        ln_each(&mut x);
        assert_eq!(x, [0.5f64.ln(), f64::NEG_INFINITY]);
    }
}
